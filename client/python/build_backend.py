"""The PEP 517 build backend of lugre-client: setuptools.build_meta, found where it is installed.

pip builds a package in an isolated environment and installs the backend's requirements into
it from an index; offline that fails (after a long wait), although Debian's python3-setuptools
and python3-wheel are right there. So pyproject.toml asks for nothing, and this module puts the
interpreter's own site-packages (those pip's isolation hides) back on sys.path, then hands over
to setuptools: `pip install ./client/python` then works offline, with or without
--no-build-isolation. Without setuptools it stops saying which Debian packages to install.
"""
from __future__ import annotations

import site
import sys

for _dir in site.getsitepackages() + [site.getusersitepackages()]:
    if _dir not in sys.path:
        sys.path.append(_dir)  # after pip's entries: what pip installed for the build wins

try:
    from setuptools import build_meta as _st
    import wheel  # noqa: F401 - setuptools < 70 builds wheels with it
except ImportError as _e:
    raise ImportError(f"building lugre-client needs setuptools and wheel ({_e}): install "
                      "Debian's python3-setuptools and python3-wheel (scripts/deps.sh)") from _e

build_wheel = _st.build_wheel
build_sdist = _st.build_sdist
prepare_metadata_for_build_wheel = _st.prepare_metadata_for_build_wheel
build_editable = getattr(_st, "build_editable", None)
prepare_metadata_for_build_editable = getattr(_st, "prepare_metadata_for_build_editable", None)


def get_requires_for_build_wheel(config_settings=None):  # noqa: ANN001, ANN201 - PEP 517
    """Nothing to fetch: setuptools and wheel are imported above already."""
    return []


def get_requires_for_build_sdist(config_settings=None):  # noqa: ANN001, ANN201 - PEP 517
    return []


def get_requires_for_build_editable(config_settings=None):  # noqa: ANN001, ANN201 - PEP 660
    return []
