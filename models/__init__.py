"""MJCF models, shipped as package data (``importlib.resources.files("proactive.models")``)."""
