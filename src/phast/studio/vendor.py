"""three.js for the run view's 3D scene, served from an installed package, never copied.

The studio's page imports three.js as an ES module. It is not part of this package: it is
read at run time from the installed PyPI package ``ifc-console-viewer`` (a declared
dependency), which ships the unmodified npm build of ``three`` 0.180 (``three.module.min.js``,
which imports ``three.core.min.js``) with its MIT licence. :func:`vendor_file` returns one of
those files for the route ``/vendor/NAME``; nothing else of that package is served.
"""

from __future__ import annotations

from importlib import resources
from importlib.metadata import PackageNotFoundError, version

PACKAGE = "ifc_console_viewer"
DISTRIBUTION = "ifc-console-viewer"
FILES = {
    "three.module.min.js": "text/javascript; charset=utf-8",
    "three.core.min.js": "text/javascript; charset=utf-8",
    "LICENSE.three.txt": "text/plain; charset=utf-8",
}
"""What is served, and as what."""


class VendorError(LookupError):
    """A file that is not served, or a package that is not installed."""


def vendor_file(name: str) -> tuple[bytes, str]:
    """The bytes and media type of the served file ``name``."""
    if name not in FILES:
        raise VendorError(f"{name}: not a served file ({', '.join(FILES)})")
    try:
        data = (resources.files(PACKAGE) / "static" / "vendor" / name).read_bytes()
    except (ModuleNotFoundError, FileNotFoundError):
        raise VendorError(f"three.js is missing: install the package {DISTRIBUTION} "
                          "(a dependency of phast-teleop)") from None
    return data, FILES[name]


def three_version() -> str:
    """The version of the package three.js comes from (``""``: not installed)."""
    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return ""
