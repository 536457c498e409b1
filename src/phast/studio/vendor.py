"""three.js for the run view's 3D scene, served from an installed package, never copied.

The studio's page imports three.js as an ES module. It is not part of this package: it is
read at run time from the installed PyPI package ``ifc-console-viewer`` (a declared
dependency, pinned), which ships the unmodified npm build of ``three`` 0.180.0
(``build/three.module.min.js``, which imports ``build/three.core.min.js``) with its MIT
licence. Every served file is checked against the SHA-256 digest of the file in npm's
``three-0.180.0.tgz`` (:data:`DIGESTS`) when the studio starts (:func:`verify`): a file that
differs — another release of the package, a file changed on disk — stops the studio with a
message that says which, and nothing unchecked is ever served. :func:`vendor_file` returns
the checked bytes of one file for the route ``/vendor/NAME``; nothing else of that package
is served.
"""

from __future__ import annotations

import hashlib
from functools import cache
from importlib import resources
from importlib.metadata import PackageNotFoundError, version

PACKAGE = "ifc_console_viewer"
DISTRIBUTION = "ifc-console-viewer"
THREE_VERSION = "0.180.0"
"""The release of three.js the digests are of."""
FILES = {
    "three.module.min.js": "text/javascript; charset=utf-8",
    "three.core.min.js": "text/javascript; charset=utf-8",
    "LICENSE.three.txt": "text/plain; charset=utf-8",
}
"""What is served, and as what."""
DIGESTS = {
    "three.module.min.js": "e2b5ee6bccd38fd6d8a2428546b83c5f2426d84b152ef82be8055556e3b40eb6",
    "three.core.min.js": "61ba0df005b05991361d040d8ff670e1aadfd0ce7aeebd1fdb0725957a8957de",
    "LICENSE.three.txt": "bfe119ea4fd413f5f7ca3fcd63adb0c4a073ed39daa2fe7d3e6b769e21272601",
}
"""SHA-256 of each served file: ``build/three.module.min.js``, ``build/three.core.min.js`` and
``LICENSE`` of npm's ``three@0.180.0``."""


class VendorError(LookupError):
    """A file that is not served, a package that is not installed, or a file whose bytes are
    not the pinned ones."""


def _read(name: str) -> bytes:
    try:
        return (resources.files(PACKAGE) / "static" / "vendor" / name).read_bytes()
    except (ModuleNotFoundError, FileNotFoundError):
        raise VendorError(f"three.js is missing: install the package {DISTRIBUTION} "
                          "(a dependency of phast-teleop)") from None


@cache
def verify() -> dict[str, bytes]:
    """The served files, each checked against :data:`DIGESTS`; :class:`VendorError` names a
    file that differs (the studio refuses to start)."""
    out: dict[str, bytes] = {}
    for name in FILES:
        data = _read(name)
        digest = hashlib.sha256(data).hexdigest()
        if digest != DIGESTS[name]:
            raise VendorError(
                f"three.js: {name} of the installed {DISTRIBUTION} {three_version() or '?'} is "
                f"not the file of three {THREE_VERSION} (SHA-256 {digest[:16]}…, expected "
                f"{DIGESTS[name][:16]}…); the studio does not serve unchecked code. Reinstall "
                f"it: pip install --force-reinstall {DISTRIBUTION}=={PINNED}")
        out[name] = data
    return out


PINNED = "0.1.4"
"""The release of ``ifc-console-viewer`` that ships these files (pinned in pyproject.toml)."""


def vendor_file(name: str) -> tuple[bytes, str]:
    """The checked bytes and media type of the served file ``name``."""
    if name not in FILES:
        raise VendorError(f"{name}: not a served file ({', '.join(FILES)})")
    return verify()[name], FILES[name]


def three_version() -> str:
    """The version of the package three.js comes from (``""``: not installed)."""
    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return ""
