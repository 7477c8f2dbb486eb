"""Reading interface files from disk: one file, one package, or whole trees of packages."""

from __future__ import annotations

import os
from pathlib import Path

from aiorobo._errors import InterfaceError

from ._derived import parse_action, parse_service
from ._hashing import Spec
from ._interface_set import InterfaceSet
from ._msg_parser import parse_message
from ._names import INTERFACE_KINDS, is_valid_package_name, is_valid_type_name

__all__ = ["load_package", "load_tree", "parse_file"]

_KIND_EXTENSIONS = {kind: ext for ext, kind in INTERFACE_KINDS.items()}


def _read(path: Path) -> str:
    try:
        return path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InterfaceError(f"not UTF-8 text: {exc.reason}", path=str(path)) from None
    except OSError as exc:
        raise InterfaceError(
            f"cannot read the file: {exc.strerror or exc}", path=str(path)
        ) from None


def parse_file(path: str | os.PathLike[str]) -> Spec:
    """Parse one ``<pkg>/msg/<Name>.msg``, ``<pkg>/srv/<Name>.srv`` or
    ``<pkg>/action/<Name>.action`` file; the package is the folder name."""
    file = Path(path)
    where = str(path)
    kind = INTERFACE_KINDS.get(file.suffix)
    if kind is None:
        raise InterfaceError("interface files end in .msg, .srv or .action", path=where)
    if file.parent.name != kind:
        raise InterfaceError(
            f"a {file.suffix} file must be in a folder named {kind!r} (<pkg>/{kind}/<Name>"
            f"{file.suffix})",
            path=where,
        )
    package = file.parent.parent.name
    if not is_valid_package_name(package):
        raise InterfaceError(
            f"invalid package name {package!r} (the folder holding {kind}/)", path=where
        )
    if not is_valid_type_name(file.stem):
        raise InterfaceError(
            f"invalid type name {file.stem!r}: CamelCase, starting with A-Z", path=where
        )
    text = _read(file)
    name = f"{package}/{kind}/{file.stem}"
    if kind == "msg":
        return parse_message(text, name, path=where)
    if kind == "srv":
        return parse_service(text, name, path=where)
    return parse_action(text, name, path=where)


def _interface_files(package_dir: Path) -> list[Path]:
    files: list[Path] = []
    for kind, ext in _KIND_EXTENSIONS.items():
        try:
            with os.scandir(package_dir / kind) as entries:
                names = sorted(e.name for e in entries if e.name.endswith(ext) and e.is_file())
        except (FileNotFoundError, NotADirectoryError):
            continue
        except OSError as exc:
            raise InterfaceError(
                f"cannot list the folder: {exc.strerror or exc}", path=str(package_dir / kind)
            ) from None
        files.extend(package_dir / kind / name for name in names)
    return files


def load_package(path: str | os.PathLike[str]) -> list[Spec]:
    """Parse every interface file of one package folder (its msg/, srv/ and action/)."""
    package_dir = Path(path)
    if not package_dir.is_dir():
        raise InterfaceError("not a package folder", path=str(path))
    return [parse_file(file) for file in _interface_files(package_dir)]


def _package_dirs(root: Path) -> list[Path]:
    """Folders under ``root`` (itself included) that have a msg/, srv/ or action/ folder."""
    found: list[Path] = []
    for dirpath, dirnames, _ in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith((".", "__")))
        if any(kind in dirnames for kind in _KIND_EXTENSIONS):
            found.append(Path(dirpath))
            dirnames[:] = [d for d in dirnames if d not in _KIND_EXTENSIONS]
    return found


def load_tree(*roots: str | os.PathLike[str], resolve: bool = True) -> InterfaceSet:
    """Load every package found under the given roots into one :class:`InterfaceSet`.

    Several roots let user packages refer to the shipped ones. With ``resolve`` (the
    default) every nested reference is checked (:meth:`InterfaceSet.resolve`).
    """
    interfaces = InterfaceSet()
    for root in roots:
        root_dir = Path(root)
        if not root_dir.is_dir():
            raise InterfaceError("not a folder of interface packages", path=str(root))
        for package_dir in _package_dirs(root_dir):
            interfaces.update(load_package(package_dir))
    if resolve:
        interfaces.resolve()
    return interfaces
