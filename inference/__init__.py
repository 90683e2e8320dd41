"""Inferring robot2's policy: features, likelihoods, estimators, uncertainty, bonuses."""
