"""Output folders that appear whole or not at all, and never replace a user's files.

Every command that writes a folder (`robmot run --out`, `robmot track OUT`, `robmot report
--publish`, `robmot reproduce`, `robmot tune-online --out`) goes through here:

- A folder *kind* names the marker file its writer puts in the folder (`.robmot-run`, ...).
  The marker lists every file and folder the writer wrote, with each file's size and
  SHA-256 (a manifest). An existing folder is replaced only when it is empty, or holds the
  kind's marker and nothing but the entries it lists, each a plain file (no link, folder,
  fifo) with the size and hash the writer left; anything else is refused with one line
  naming the folder and the first foreign or changed entry (a user's files are never deleted
  or overwritten). A marker without a list (written before the list existed) falls back to
  the kind's own names: every entry must match one of the writer's name patterns for its
  place in the tree *and* be a plain file (or a folder where the writer makes one).
- The new folder is built in a hidden sibling `.NAME.tmp-<pid>-<random>` and swapped into
  place with two renames when complete; an error or a signal removes the temporary folder,
  so a failure part-way leaves the old folder as it was.
- Temporary siblings left by a process that no longer runs (killed with SIGKILL, a power
  cut) are swept on the next start; a previous folder moved aside (`.NAME.old-<pid>-...`)
  by a process killed between the two renames is moved back.
- `replace_in(folder, kind, name)`: one more file a later command adds to an owned folder
  (`robmot view` writes RUN/recording.rrd): written aside, renamed into place and entered in
  the manifest; refused when the file there is not the one the manifest lists.
- `claim_folder(path, kind, flag)`: a folder a command writes into over several starts (a
  work folder, a study folder) is claimed before any work: new or empty, it gets the kind's
  marker; marked by that kind, it is used; anything else is refused.
- `FileSet` / `staged_files`: files a writer owns inside a folder it shares with others (a
  study's report.md and fig_*.png beside its results): built in a hidden subfolder, then
  swapped in with signals held, so Ctrl-C leaves the old set whole or the new one whole.
- `check_distinct(outputs, inputs)`: an output path equal to an input or to another output
  is refused up front.
"""
from __future__ import annotations

import errno
import fnmatch
import hashlib
import json
import os
import re
import secrets
import shutil
import stat
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sim.base.errors import UserError
from sim.base.pool import held_signals
from sim.io.files import _FILE_MODE as FILE_MODE
from sim.io.files import write_atomic

MANIFEST_FORMAT = "robmot-folder/2"


@dataclass(frozen=True)
class FolderKind:
    """What a writer's folder looks like: its marker file and the entries it may hold."""

    what: str                      # e.g. "run folder", said in errors
    marker: str                    # file the writer puts in the folder, e.g. ".robmot-run"
    entries: tuple[str, ...]       # glob patterns (top level) of what else it may hold
    note: str = ""                 # the marker's text (what wrote it, what replaces it)
    # for a marker without a manifest (written before it existed): regular expressions of
    # the relative paths (with '/') of the files and of the folders the writer makes
    files: tuple[str, ...] = ()
    dirs: tuple[str, ...] = ()

    def legacy_file(self, rel: str) -> bool:
        return any(re.fullmatch(p, rel) for p in self.files)

    def legacy_dir(self, rel: str) -> bool:
        return any(re.fullmatch(p, rel) for p in self.dirs)


_SEQ = r"\d{4,}\.txt"
RUN = FolderKind("run folder", ".robmot-run",
                 ("truth", "detections", "detections_meta", "tracks", "metrics.json",
                  "config.yaml", "recording.rrd"),      # recording.rrd: `robmot view`
                 "written by `robmot run`; replaced as a whole by the next run into it\n",
                 files=(rf"(truth|detections|detections_meta|tracks)/{_SEQ}", "metrics.json",
                        "config.yaml", "recording.rrd"),
                 dirs=("truth", "detections", "detections_meta", "tracks"))
TRACKS = FolderKind("track folder", ".robmot-tracks", ("[0-9][0-9][0-9][0-9]*.txt",),
                    "written by `robmot track`; replaced as a whole by the next run into it\n",
                    files=(_SEQ,))
REPORT = FolderKind("published report", ".robmot-report", ("README.md", "fig_*.png",
                                                          "effects.json"),
                    "written by `robmot report --publish` or `robmot reproduce`; README.md and "
                    "fig_*.png here are replaced as a whole by the next publish\n",
                    files=("README.md", r"fig_[^/]*\.png"))
# `robmot tune-online --out`: a published report that also ships its tuned preset files
TUNED_REPORT = FolderKind("published report", ".robmot-report", ("README.md", "fig_*.png",
                                                                 "presets"),
                          "written by `robmot tune-online`; README.md, fig_*.png and presets/ "
                          "here are replaced as a whole by the next one\n",
                          files=("README.md", r"fig_[^/]*\.png", r"presets/[^/]+\.ya?ml"),
                          dirs=("presets",))
# `robmot reproduce --tracks`: one track folder per detector and variant, and results.json
REPRODUCE = FolderKind("reproduction folder", ".robmot-reproduce",
                       ("casa", "pointrcnn", "pvrcnn", "second", "sim", "results.json"),
                       "written by `robmot reproduce`; replaced as a whole by the next one\n",
                       files=(rf"(casa|pointrcnn|pvrcnn|second|sim)(/[^/]+)*/({_SEQ}|\.robmot-"
                              r"tracks|[^/]+\.json)", "results.json"),
                       dirs=(r"(casa|pointrcnn|pvrcnn|second|sim)(/[^/]+)*",))
# folders a command writes into over several starts (claim_folder): the marker alone says
# the folder is the command's (its content is the command's working state)
SIM_TO_REAL_WORK = FolderKind("sim-to-real work folder", ".robmot-sim-to-real-work", (),
                              "work folder of `robmot sim-to-real` (replays, tracks, "
                              "results.json): everything here is its own and may be replaced "
                              "by its next run\n")
TUNE_ONLINE_WORK = FolderKind("tune-online work folder", ".robmot-tune-online-work", (),
                              "work folder of `robmot tune-online` (searches, preset files, "
                              "tracks, results.json): everything here is its own and may be "
                              "replaced by its next run\n")
STUDY = FolderKind("study folder", ".robmot-study",
                   ("study.yaml", "results.d", "errors.d", "runs", "results.parquet",
                    "report.md", "fig_*.png", ".robmot-study.lock", ".robmot-study-report"),
                   "written by `robmot study`: its results (results.d, results.parquet), "
                   "failures (errors.d), runs and report; resumed by the same study\n")

_TEMP_RE = re.compile(r"^\.(?P<name>.+)\.(?P<tag>tmp|old)-(?P<pid>\d+)(?:-[0-9a-f]+)?$")


# --------------------------------------------------------------------------------------------
# manifests: what a writer wrote, file by file
# --------------------------------------------------------------------------------------------
def _digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _walk(folder: Path, rel: str = "") -> Iterator[tuple[str, str]]:
    """(relative path, kind) of every entry under `folder`, depth first, sorted by name;
    kind is 'file' (a plain file), 'dir' (a real folder) or 'other' (a link, fifo, ...)."""
    with os.scandir(folder) as it:
        entries = sorted(it, key=lambda e: e.name)
    for e in entries:
        r = f"{rel}{e.name}"
        st = e.stat(follow_symlinks=False)
        if stat.S_ISDIR(st.st_mode):
            yield r, "dir"
            yield from _walk(Path(e.path), r + "/")
        elif stat.S_ISREG(st.st_mode):
            yield r, "file"
        else:
            yield r, "other"


def manifest_of(folder: Path, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """{'files': {rel: [size, sha256]}, 'dirs': [rel, ...]} of everything under `folder`
    but the top-level names in `skip`."""
    files: dict[str, list[Any]] = {}
    dirs: list[str] = []
    for rel, kind in _walk(folder):
        if rel.split("/", 1)[0] in skip:
            continue
        if kind == "dir":
            dirs.append(rel)
        elif kind == "file":
            p = folder / rel
            files[rel] = [p.stat().st_size, _digest(p)]
    return {"files": files, "dirs": dirs}


def write_marker(folder: Path, kind: FolderKind) -> None:
    """The kind's marker, with the manifest of everything now in `folder`."""
    m = manifest_of(folder, skip=(kind.marker,))
    text = json.dumps({"note": kind.note.strip(), "format": MANIFEST_FORMAT, **m}, indent=1)
    _write_text_atomic(folder / kind.marker, text + "\n")


def read_manifest(marker: Path) -> dict[str, Any] | None:
    """The manifest a marker holds, or None for a marker written before manifests (text)."""
    try:
        data = json.loads(marker.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError):
        return None
    if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
        return None
    files = data.get("files")
    dirs = data.get("dirs")
    if not isinstance(files, dict) or not isinstance(dirs, list):
        return None
    return {"files": files, "dirs": dirs}


def _write_text_atomic(path: Path, text: str) -> None:
    write_atomic(path, text)


def _same(path: Path, listed: Any) -> bool:
    """Is the plain file `path` one of the listed [size, sha256] (or a list of them)?"""
    if not isinstance(listed, list) or not listed:
        return False
    options = listed if isinstance(listed[0], list) else [listed]
    size = path.stat().st_size
    candidates = [o for o in options if isinstance(o, list) and len(o) == 2 and o[0] == size]
    if not candidates:
        return False
    digest = _digest(path)
    return any(o[1] == digest for o in candidates)


def _alts(listed: Any) -> list[Any]:
    """The [size, sha256] options of a listed entry (one, or several while a swap runs)."""
    if isinstance(listed, list) and listed and isinstance(listed[0], list):
        return list(listed)
    return [listed]


def foreign_entry(folder: Path, kind: FolderKind) -> str | None:
    """The first entry of `folder` its writer did not leave there, said as
    "'NAME', which robmot did not write" (or '... which was changed since', '..., a folder
    where robmot wrote none', ...); None when every entry is the writer's."""
    folder = Path(folder)
    manifest = read_manifest(folder / kind.marker)
    for rel, what in _walk(folder):
        if rel == kind.marker or (what == "file" and _stale_temp(rel, kind, manifest)):
            continue
        if manifest is not None:
            if what == "dir" and rel in manifest["dirs"]:
                continue
            if what == "file" and rel in manifest["files"]:
                if _same(folder / rel, manifest["files"][rel]):
                    continue
                return f"{rel!r}, which was changed since robmot wrote it"
        else:
            if what == "dir" and kind.legacy_dir(rel):
                continue
            if what == "file" and kind.legacy_file(rel):
                continue
        return _foreign(rel, what)
    return None


def _stale_temp(rel: str, kind: FolderKind, manifest: dict[str, Any] | None) -> bool:
    """A temporary file replace_in left beside one of the folder's own files when its process
    was killed (SIGKILL): `.NAME.tmp-<pid>-<hex>` of a process that no longer runs, NAME a
    file the folder lists (or, under an old marker, one of the writer's names). Replacing the
    folder removes it with the rest."""
    m = _TEMP_RE.match(rel)
    if not m or m["tag"] != "tmp" or _alive(int(m["pid"])):
        return False
    name = m["name"]
    return name in manifest["files"] if manifest is not None else kind.legacy_file(name)


def _foreign(rel: str, what: str) -> str:
    if what == "dir":
        return f"{rel + '/'!r}, a folder robmot did not write"
    if what == "other":
        return f"{rel!r}, a link or special file robmot did not write"
    return f"{rel!r}, which robmot did not write"


def foreign_entries(folder: Path, kind: FolderKind) -> list[str]:
    """Top-level names in `folder` that match none of the kind's name patterns (sorted): a
    quick look by name only; foreign_entry is the check."""
    return sorted(p.name for p in folder.iterdir()
                  if p.name != kind.marker
                  and not any(fnmatch.fnmatchcase(p.name, pat) for pat in kind.entries))


def _folder_of_its_own(path: str | Path, flag: str) -> Path:
    """`path` as a Path; UserError naming `flag` when it is . or .., or exists and is not a
    folder (a file, a link)."""
    path = Path(path)
    if path.name in ("", ".", ".."):
        raise UserError(f"{path}: {flag} must name a folder of its own (not . or ..); "
                        "choose a new folder")
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        raise UserError(f"{path}: {flag} exists and is not a folder")
    return path


def check_target(path: str | Path, kind: FolderKind, flag: str) -> Path:
    """Refuse, before any work, a target that is not ours to replace or cannot be written.
    `flag` names the argument in the message (e.g. '--out')."""
    path = _folder_of_its_own(path, flag)
    if path.is_dir():
        try:
            entries = list(path.iterdir())
        except OSError as exc:
            raise UserError(f"{path}: {flag}: cannot list the folder ({exc.strerror})") from None
        if entries:
            marker = path / kind.marker
            if marker.is_symlink() or not marker.is_file():
                raise UserError(f"{path}: {flag} exists and is not a {kind.what} (no "
                                f"{kind.marker} marker; it holds {_first(entries)}); choose "
                                "another folder or an empty one")
            try:
                foreign = foreign_entry(path, kind)
            except OSError as exc:
                raise UserError(f"{path}: {flag}: cannot read the folder ({exc.strerror}: "
                                f"{exc.filename})") from None
            if foreign:
                raise UserError(f"{path}: {flag} is a {kind.what} but also holds {foreign}; "
                                "move it away or choose another folder")
    _check_parent(path, flag)
    return path


def check_output_file(path: str | Path, flag: str) -> Path:
    """Refuse, before any work, an output file that cannot be written: a folder, a name
    like '.', a parent that is a file or not writable."""
    path = Path(path)
    if path.name in ("", ".", "..") or path.is_dir():
        raise UserError(f"{path}: {flag} must name a file, not a folder")
    _check_parent(path, flag)
    return path


def check_apart(a: str | Path, flag_a: str, b: str | Path, flag_b: str) -> None:
    """Refuse, before any work, two output folders that are the same folder or one inside the
    other (one command's report swapped into place would take the other's files with it)."""
    pa, pb = Path(a).resolve(), Path(b).resolve()
    if pa == pb or pa.is_relative_to(pb) or pb.is_relative_to(pa):
        how = "the same folder" if pa == pb else "one inside the other"
        raise UserError(f"{a}: {flag_a} and {flag_b} {b} are {how}; give them separate "
                        "folders")


def _same_path(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return Path(os.path.abspath(a)).resolve() == Path(os.path.abspath(b)).resolve()


def check_distinct(outputs: dict[str, Any], inputs: dict[str, Any] | None = None) -> None:
    """Refuse, before any work, an output that is one of the inputs or another output.
    `outputs` and `inputs` map a flag (as said in the message) to a path (None: not given);
    an input flag may map to a list of paths (the files of a folder the command reads)."""
    outs = [(flag, Path(p)) for flag, p in outputs.items() if p is not None]
    for i, (flag, path) in enumerate(outs):
        for other, opath in outs[:i]:
            if _same_path(path, opath):
                raise UserError(f"{path}: {flag} is also {other}: give each output its own "
                                "file")
        for iflag, value in (inputs or {}).items():
            for ipath in ([] if value is None else
                          value if isinstance(value, (list, tuple)) else [value]):
                if _same_path(path, Path(ipath)):
                    what = iflag if Path(ipath) == Path(str(value)) else f"{iflag} ({ipath})"
                    raise UserError(f"{path}: {flag} is also the input {what}, which would be "
                                    "overwritten; choose another output file")


def _first(entries: Iterable[Path]) -> str:
    names = sorted(p.name for p in entries)
    return repr(names[0]) + (f" and {len(names) - 1} more" if len(names) > 1 else "")


def _check_parent(path: Path, flag: str) -> None:
    parent = path.absolute().parent
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise UserError(f"{path}: {flag}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        why = ("read-only file system" if os.statvfs(probe).f_flag & os.ST_RDONLY
               else "permission denied")
        raise UserError(f"{path}: {flag}: cannot write in {probe} ({why})")


def sweep_stale(path: str | Path) -> None:
    """Remove temporary siblings of `path` left by processes that no longer run; move back a
    previous folder such a process had moved aside."""
    path = Path(path)
    parent = path.parent
    if not parent.is_dir():
        return
    for p in parent.iterdir():
        m = _TEMP_RE.match(p.name)
        if not m or m["name"] != path.name or _alive(int(m["pid"])):
            continue
        if m["tag"] == "old" and not path.exists():
            os.replace(p, path)
        elif p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return False          # our own pid: a leftover of an earlier process that had it
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextmanager
def staged(path: str | Path, kind: FolderKind, flag: str) -> Iterator[Path]:
    """Yield an empty temporary folder; when the block succeeds it gets the kind's marker
    (with the manifest of what the block wrote) and replaces `path` (checked as
    `check_target`). On any error or signal it is removed and `path` is left as it was.
    OSErrors (read-only, disk full) become one UserError."""
    path = check_target(path, kind, flag)
    sweep_stale(path)
    tag = f"{os.getpid()}-{secrets.token_hex(4)}"
    tmp = path.parent / f".{path.name}.tmp-{tag}"
    try:
        try:
            tmp.mkdir(parents=True)
        except OSError as exc:
            raise _os_error(path, flag, exc) from None
        try:
            yield tmp
            write_marker(tmp, kind)
            check_target(path, kind, flag)       # nobody put files there meanwhile
            _swap(tmp, path, tag)
        except OSError as exc:
            raise _os_error(path, flag, exc) from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def check_replace_in(folder: str | Path, kind: FolderKind, name: str, flag: str) -> Path:
    """Refuse, before any work, to write `folder/name` over a file that is not the one the
    folder's writer (or an earlier replace_in) left: a user's file, a changed one, a folder or
    a link. A folder without the kind's marker is not an owned folder: `name` is then an
    ordinary output file (replaced when it is a plain file)."""
    folder = Path(folder)
    target = folder / name
    check_output_file(target, flag)
    if not (target.exists() or target.is_symlink()):
        return target
    st = target.lstat()
    if not stat.S_ISREG(st.st_mode):
        raise UserError(f"{target}: {flag} exists and is not a plain file; move it away or "
                        "choose another output file")
    marker = folder / kind.marker
    if marker.is_file() and not marker.is_symlink():
        manifest = read_manifest(marker)
        ours = (_same(target, manifest["files"].get(name)) if manifest is not None
                else kind.legacy_file(name))
        if not ours:
            raise UserError(f"{target}: {flag}: this {kind.what} holds a {name} robmot did not "
                            "write (or that was changed since); move it away or choose "
                            "another output file")
    return target


@contextmanager
def replace_in(folder: str | Path, kind: FolderKind, name: str, flag: str) -> Iterator[Path]:
    """Yield a temporary path for `folder/name` (checked as check_replace_in); when the block
    succeeds it is renamed into place and, in a folder with a manifest, entered in it. The
    manifest first lists the old and the new file, then the new one only, and the renames run
    with SIGINT and SIGTERM held: at any moment the folder is its writer's."""
    folder = Path(folder)
    target = check_replace_in(folder, kind, name, flag)
    sweep_stale(target)
    marker = folder / kind.marker
    manifest = read_manifest(marker) if marker.is_file() else None
    tmp = folder / f".{name}.tmp-{os.getpid()}-{secrets.token_hex(4)}"
    try:
        yield tmp
        os.chmod(tmp, FILE_MODE)
        with held_signals():
            if manifest is None:
                os.replace(tmp, target)
            else:
                new = [tmp.stat().st_size, _digest(tmp)]
                old = manifest["files"].get(name)
                if old is not None:
                    _write_manifest(marker, kind, manifest, name, _alts(old) + [new])
                os.replace(tmp, target)
                _write_manifest(marker, kind, manifest, name, new)
    except OSError as exc:
        raise _os_error(target, flag, exc) from None
    finally:
        tmp.unlink(missing_ok=True)


def _write_manifest(marker: Path, kind: FolderKind, manifest: dict[str, Any], name: str,
                    entry: Any) -> None:
    files = dict(manifest["files"])
    files[name] = entry
    text = json.dumps({"note": kind.note.strip(), "format": MANIFEST_FORMAT, "files": files,
                       "dirs": manifest["dirs"]}, indent=1)
    _write_text_atomic(marker, text + "\n")


# --------------------------------------------------------------------------------------------
# folders a command writes into over several starts
# --------------------------------------------------------------------------------------------
def adopt_hint(kind: FolderKind) -> str:
    """How to keep a work folder an earlier robmot wrote, before work folders were marked."""
    return (f" (a work folder an earlier robmot wrote: create the empty file {kind.marker} in "
            "it to keep it)")


def check_claim(path: str | Path, kind: FolderKind, flag: str, legacy: Any = None,
                hint: str = "") -> bool:
    """Refuse, before any work and writing nothing, a folder claim_folder would refuse.
    True when the folder is already the command's (marked)."""
    path = _folder_of_its_own(path, flag)
    marker = path / kind.marker
    if path.is_dir():
        try:
            entries = list(path.iterdir())
        except OSError as exc:
            raise UserError(f"{path}: {flag}: cannot list the folder ({exc.strerror})") from None
        if marker.is_file() and not marker.is_symlink():
            return True
        if entries and not (legacy is not None and legacy(path)):
            raise UserError(f"{path}: {flag} exists and is not a {kind.what} (no "
                            f"{kind.marker} marker; it holds {_first(entries)}); choose "
                            f"another folder or an empty one{hint}")
    _check_parent(path, flag)
    return False


def claim_folder(path: str | Path, kind: FolderKind, flag: str, legacy: Any = None,
                 hint: str = "") -> Path:
    """Before any work: make `path` a folder of `kind`'s command, or refuse it. A new or empty
    folder gets the kind's marker; a folder with the marker is the command's; `legacy(path)`
    (optional) may accept an unmarked folder an earlier version of the command wrote, which
    then gets the marker. Anything else is refused with one line (check_claim)."""
    path = Path(path)
    if check_claim(path, kind, flag, legacy, hint):
        return path
    try:
        path.mkdir(parents=True, exist_ok=True)
        _write_text_atomic(path / kind.marker, kind.note)
    except OSError as exc:
        raise _os_error(path, flag, exc) from None
    return path


# --------------------------------------------------------------------------------------------
# files a writer owns inside a folder it shares
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FileSet:
    """Files one writer owns in a folder that also holds others' (a study's report beside its
    results): their names and the list (a hidden file) of what it wrote last."""

    what: str                      # e.g. "study report", said in errors
    manifest: str                  # e.g. ".robmot-study-report"
    patterns: tuple[str, ...]      # glob patterns (top level) of the writer's files

    def owns(self, name: str) -> bool:
        return any(fnmatch.fnmatchcase(name, pat) for pat in self.patterns)


STUDY_REPORT = FileSet("study report", ".robmot-study-report", ("report.md", "fig_*.png"))


def _read_set(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError, UnicodeDecodeError):
        return {}                  # unreadable: nothing is known to be the writer's
    files = data.get("files") if isinstance(data, dict) else None
    return files if isinstance(files, dict) else {}


def check_files(folder: str | Path, fs: FileSet, flag: str) -> list[str]:
    """Refuse, before any work, a folder where a name of the writer's holds anything it did
    not write: a folder or link (fig_dir.png/), a file not in its list or changed since. With
    no list yet (a report written before lists existed) its plain files count as its own.
    Returns the writer's names now there."""
    folder = Path(folder)
    listed = _read_set(folder / fs.manifest)
    mine: list[str] = []
    if not folder.is_dir():
        return mine
    for e in sorted(folder.iterdir(), key=lambda p: p.name):
        if not fs.owns(e.name):
            continue
        st = e.lstat()
        if stat.S_ISDIR(st.st_mode):
            why = f"{e.name + '/'!r}, a folder robmot did not write"
        elif not stat.S_ISREG(st.st_mode):
            why = f"{e.name!r}, a link or special file robmot did not write"
        elif listed is None or (e.name in listed and _same(e, listed[e.name])):
            mine.append(e.name)
            continue
        elif e.name in listed:
            why = f"{e.name!r}, which was changed since robmot wrote it"
        else:
            why = f"{e.name!r}, which robmot did not write"
        raise UserError(f"{folder}: {flag}: the {fs.what} would replace {why}; move it away "
                        "and run again")
    return mine


@contextmanager
def staged_files(folder: str | Path, fs: FileSet, flag: str) -> Iterator[Path]:
    """Yield an empty hidden subfolder of `folder` to write the new set of files in; when the
    block succeeds they replace the old set (checked as check_files): the list first names
    old and new files, then the renames and removals run with SIGINT and SIGTERM held, then
    the list names the new files only. Ctrl-C at any moment leaves the old set whole or the
    new one whole; an error or a signal in the block removes the subfolder."""
    folder = Path(folder)
    check_files(folder, fs, flag)
    sweep_stale(folder / fs.manifest)
    tmp = folder / f".{fs.manifest}.tmp-{os.getpid()}-{secrets.token_hex(4)}"
    try:
        try:
            tmp.mkdir(parents=True)
        except OSError as exc:
            raise _os_error(folder, flag, exc) from None
        yield tmp
        try:
            new = {}
            for e in sorted(tmp.iterdir(), key=lambda p: p.name):
                if not fs.owns(e.name) or not e.is_file():
                    raise ValueError(f"{fs.what}: {e.name} is not one of {fs.patterns}")
                new[e.name] = [e.stat().st_size, _digest(e)]
            old_names = check_files(folder, fs, flag)     # nobody put files there meanwhile
            old = _read_set(folder / fs.manifest) or {}
            both = {n: (_alts(old[n]) + [new[n]] if n in old and n in new
                        else new.get(n, old.get(n))) for n in {**old, **new}}
            for n in old_names:          # an earlier version's files (no list): listed too
                if n not in old:
                    was = [(folder / n).stat().st_size, _digest(folder / n)]
                    both[n] = [was, new[n]] if n in new else was
            with held_signals():
                _write_set(folder / fs.manifest, both)
                for n in new:
                    os.replace(tmp / n, folder / n)
                for n in old_names:
                    if n not in new:
                        (folder / n).unlink(missing_ok=True)
                _write_set(folder / fs.manifest, new)
        except OSError as exc:
            raise _os_error(folder, flag, exc) from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def start_files(folder: str | Path, fs: FileSet) -> None:
    """An empty list for `fs` in a folder the writer has just made: from now on a file under
    one of its names that it did not write is refused (without a list, plain files under its
    names count as an earlier version's)."""
    _write_set(Path(folder) / fs.manifest, {})


def _write_set(path: Path, files: dict[str, Any]) -> None:
    _write_text_atomic(path, json.dumps({"format": MANIFEST_FORMAT, "files": files},
                                        indent=1) + "\n")


def _swap(tmp: Path, path: Path, tag: str) -> None:
    old = None
    if path.exists():
        old = path.parent / f".{path.name}.old-{tag}"
        os.replace(path, old)
    os.replace(tmp, path)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _os_error(path: Path, flag: str, exc: OSError) -> UserError:
    why = {errno.ENOSPC: "no space left on the device", errno.EROFS: "read-only file system",
           errno.EACCES: "permission denied", errno.EDQUOT: "disk quota exceeded"}.get(
        exc.errno, exc.strerror or str(exc))  # type: ignore[arg-type]  # errno None: the default
    where = f" ({exc.filename})" if exc.filename else ""
    return UserError(f"{path}: {flag}: cannot write the output: {why}{where}; nothing was "
                     "changed")
