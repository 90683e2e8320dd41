"""The documentation site's reference covers the API: every name that ``proactive``
exports has an entry in docs/reference/api.md (``make docs`` builds it with warnings as
errors, so an entry that does not resolve fails there)."""

from __future__ import annotations

import re

import proactive
from tests.helpers import ROOT


def test_every_exported_name_has_an_api_reference_entry():
    page = (ROOT / "docs" / "reference" / "api.md").read_text()
    documented = set(re.findall(r"^\.\. auto\w+:: proactive\.(\w+)$", page, re.M))
    missing = sorted(set(proactive.__all__) - documented)
    assert not missing, f"docs/reference/api.md has no entry for proactive.{missing}"

