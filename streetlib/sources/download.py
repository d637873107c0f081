"""Source files fetched once into a cache: checksummed, resumable, atomic.

A recipe names a remote source as a mapping ``{url, sha256, path}``
(:class:`streetlib.recipe.RemoteFile`). :func:`fetch` turns it into a local
file, trying in this order:

1. the data root (``--data-root DIR`` or ``$STREETLIB_DATA_ROOT``): the file at
   ``DIR/path``, checked against ``path_sha256`` (or ``sha256``). This is how a
   recipe that downloads online reads a local folder of the same files offline;
2. the cache (``--cache DIR``, ``$STREETLIB_CACHE``, default
   ``~/.cache/streetlib``): the file at ``DIR/HOST/URL-PATH``, checked against
   ``sha256``;
3. a download into the cache: streamed to ``NAME.part``, resumed with an HTTP
   range request after a cut connection (also across runs), checked against
   ``sha256``, then renamed, so a file under its final name is always complete.

Offline (``--offline`` or ``$STREETLIB_OFFLINE=1``, or when no connection can
be made) the error names the URL and the path where a manually downloaded copy
can be put. A checksum mismatch is an error naming the file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import re
import time
import urllib.parse
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from streetlib.atomic import locked
from streetlib.errors import StreetlibError
from streetlib.recipe import Area, ElevationSource, Recipe, RemoteFile

CACHE_ENV = "STREETLIB_CACHE"
DATA_ROOT_ENV = "STREETLIB_DATA_ROOT"
OFFLINE_ENV = "STREETLIB_OFFLINE"

CHUNK_BYTES = 1 << 20


class _Incomplete(Exception):
    """The server closed the connection before sending every byte."""


@dataclasses.dataclass(frozen=True)
class FetchOptions:
    """Where remote sources are looked for and how they are downloaded.

    ``None`` fields take their environment defaults (:func:`default_cache_dir`,
    ``$STREETLIB_DATA_ROOT``, ``$STREETLIB_OFFLINE``).
    """

    cache_dir: str | Path | None = None
    data_root: str | Path | None = None
    offline: bool | None = None
    progress: bool = True
    timeout_s: float = 60.0
    retries: int = 3
    backoff_s: float = 2.0

    def resolved(self) -> FetchOptions:
        data_root = self.data_root if self.data_root is not None else os.environ.get(DATA_ROOT_ENV) or None
        offline = self.offline if self.offline is not None else os.environ.get(OFFLINE_ENV, "") not in ("", "0")
        return dataclasses.replace(
            self,
            cache_dir=Path(self.cache_dir).expanduser() if self.cache_dir is not None else default_cache_dir(),
            data_root=Path(data_root).expanduser() if data_root else None,
            offline=offline,
        )


def default_cache_dir() -> Path:
    """``$STREETLIB_CACHE``, else ``$XDG_CACHE_HOME/streetlib``, else ``~/.cache/streetlib``."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "streetlib"


def cache_path(url: str, cache_dir: str | Path, filename: str | None = None) -> Path:
    """Where ``url`` is kept in the cache: ``cache_dir/HOST/URL-PATH``.

    Mirroring the URL keeps two upstream files of the same name apart (two
    repositories' ``network.xml.gz``) and tells a user where to put a file
    downloaded by hand. Characters other than letters, digits and ``._-``
    become ``_``.
    """
    parsed = urllib.parse.urlsplit(url)
    parts = [urllib.parse.unquote(p) for p in parsed.path.split("/") if p]
    host = (parsed.hostname or "local") + (f"_{parsed.port}" if parsed.port else "")
    name = filename or (parts[-1] if parts else "index")
    return Path(cache_dir, _safe(host), *map(_safe, parts[:-1]), _safe(name))


def _safe(part: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", part).strip("_") or "_"


# --------------------------------------------------------------------------- hashing

_HASHES: dict[tuple[str, int, int], str] = {}


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file (hex), remembered per (path, size, mtime) so a large file is hashed once per process."""
    stat = os.stat(path)
    key = (str(Path(path).resolve()), stat.st_size, stat.st_mtime_ns)
    if key not in _HASHES:
        digest = hashlib.sha256()
        with open(path, "rb") as handle:
            for chunk in iter(lambda: handle.read(CHUNK_BYTES), b""):
                digest.update(chunk)
        _HASHES[key] = digest.hexdigest()
    return _HASHES[key]


def _check(path: Path, expected: str | None, what: str) -> None:
    if expected is None:
        return
    actual = file_sha256(path)
    if actual != expected:
        raise StreetlibError(f"checksum mismatch for {path}: SHA-256 {actual}, expected {expected} ({what})")


# --------------------------------------------------------------------------- fetch


def fetch(source: RemoteFile, options: FetchOptions | None = None, *, where: str = "") -> Path:
    """A local copy of ``source``: from the data root, the cache, or downloaded once.

    Parameters
    ----------
    source : the remote file (URL, SHA-256, data-root path)
    options : cache directory, data root, offline mode, progress, network settings
    where : what to name in errors, e.g. ``"recipe r.yaml: areas[0].osm"``

    Returns
    -------
    Path of a complete, checked file.

    Raises
    ------
    StreetlibError
        On a checksum mismatch (naming the file), an HTTP error, or no
        connection / offline mode (naming the URL and where a manually
        downloaded copy can be put).
    """
    options = (options or FetchOptions()).resolved()
    prefix = f"{where}: " if where else ""
    local = Path(options.data_root, source.path) if options.data_root is not None and source.path else None
    if local is not None and local.is_file():
        _check(local, source.path_sha256 or source.sha256, f"{prefix}data-root copy of {source.url}")
        return local
    dest = cache_path(source.url, options.cache_dir, source.filename)
    hint = f"put it at {dest}"
    if local is not None:
        hint += f" (or at {local} with --data-root {options.data_root})"
    elif source.path:
        hint += f" (or give --data-root DIR with it at DIR/{source.path})"
    if dest.is_file():
        _check(dest, source.sha256, f"{prefix}cached copy of {source.url}; delete it to download it again")
        return dest
    if options.offline:
        raise StreetlibError(f"{prefix}offline and not downloaded yet: {source.url}; download it by hand and {hint}")
    try:
        return download(
            source.url,
            dest,
            sha256=source.sha256,
            progress=options.progress,
            timeout_s=options.timeout_s,
            retries=options.retries,
            backoff_s=options.backoff_s,
            hint=hint,
        )
    except StreetlibError as error:
        raise StreetlibError(f"{prefix}{error}") from None


def download(
    url: str,
    dest: str | Path,
    *,
    sha256: str | None = None,
    progress: bool = True,
    timeout_s: float = 60.0,
    retries: int = 3,
    backoff_s: float = 2.0,
    hint: str | None = None,
) -> Path:
    """Download ``url`` to ``dest``: resumable, checked, atomic.

    The bytes go to ``dest.part``; a connection that breaks after some bytes
    arrived is retried up to ``retries`` times from where it stopped (HTTP
    ``Range``), as is an HTTP 5xx answer; a ``.part`` left by an earlier run
    is resumed the same way. Only a complete file whose SHA-256 matches
    ``sha256`` (when given) is renamed to ``dest``; a mismatching download is
    deleted.

    Returns
    -------
    Path ``dest``.
    """
    import requests

    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    part = dest.with_name(dest.name + ".part")
    hint = hint or f"put it at {dest}"
    with locked(dest.parent, what="download", wait=True):
        if dest.is_file():  # another process finished it while we waited for the lock
            _check(dest, sha256, f"downloaded from {url}")
            return dest
        failures, connected = 0, False
        while True:
            try:
                _get_into(url, part, progress=progress, timeout_s=timeout_s)
                break
            except _ConnectFailed as error:
                # no server at all (offline, DNS, refused): say so at once, unless it answered before
                failures += 1
                if not connected or failures > retries:
                    raise StreetlibError(
                        f"cannot download {url} ({error}); if this machine is offline, download it by hand and {hint}"
                    ) from None
            except _HttpError as error:
                raise StreetlibError(f"download of {url} failed: {error}; download it by hand and {hint}") from None
            except (requests.RequestException, _Incomplete, _ServerError) as error:
                connected = True
                failures += 1
                if failures > retries:
                    raise StreetlibError(
                        f"cannot download {url} after {failures} tries ({_reason(error)}); "
                        f"try again later (the download resumes), or download it by hand and {hint}"
                    ) from None
            time.sleep(backoff_s * 2 ** (failures - 1))
        if sha256 is not None:
            actual = file_sha256(part)
            if actual != sha256:
                part.unlink()
                raise StreetlibError(
                    f"checksum mismatch for {dest.name} downloaded from {url}: SHA-256 {actual}, expected {sha256}; "
                    "the download was deleted (check the recipe's sha256, or try again)"
                )
        os.replace(part, dest)
    return dest


class _ServerError(Exception):
    """An HTTP 5xx / 429 answer: worth a retry."""


class _HttpError(Exception):
    """An HTTP answer that a retry will not change (404, 403, ...)."""


class _ConnectFailed(Exception):
    """No connection could be made (before any answer)."""


def _get_into(url: str, part: Path, *, progress: bool, timeout_s: float) -> None:
    """One request appending to ``part`` from its current size."""
    import requests

    from streetlib import __version__

    have = part.stat().st_size if part.exists() else 0
    # identity: byte ranges must count the file's bytes, not a compressed stream's
    headers = {"User-Agent": f"streetlib/{__version__}", "Accept-Encoding": "identity"}
    if have:
        headers["Range"] = f"bytes={have}-"
    try:
        response = requests.get(url, headers=headers, stream=True, timeout=timeout_s)
    except (requests.ConnectionError, requests.Timeout) as error:
        raise _ConnectFailed(_reason(error)) from None
    with response:
        status = response.status_code
        if status == 416 and have:
            total = _content_range_total(response.headers.get("Content-Range", ""))
            if total == have:
                return  # the .part was already complete
            part.unlink()
            raise _Incomplete("stale partial download")
        if status >= 500 or status == 429:
            raise _ServerError(f"HTTP {status} {response.reason}")
        if status not in (200, 206):
            raise _HttpError(f"HTTP {status} {response.reason}")
        if status == 206:
            start = _content_range_start(response.headers.get("Content-Range", ""))
            if start != have:
                part.unlink()
                raise _Incomplete("server resumed at the wrong offset")
            mode = "ab"
        else:
            have, mode = 0, "wb"  # the server ignored the range: start again
        length = response.headers.get("Content-Length")
        total = have + int(length) if length is not None and length.isdigit() else None
        with open(part, mode) as handle, tqdm(
            total=total, initial=have, unit="B", unit_scale=True, unit_divisor=1024,
            desc=part.name[: -len(".part")], disable=not progress, leave=False,
        ) as bar:
            # read1 hands over what has arrived, so a cut connection loses no received byte
            while chunk := _read_some(response.raw):
                handle.write(chunk)
                bar.update(len(chunk))
    if total is not None and part.stat().st_size < total:
        raise _Incomplete(f"{part.stat().st_size} of {total} bytes")


def _read_some(raw) -> bytes:
    import requests
    from urllib3.exceptions import HTTPError as Urllib3Error

    try:
        return raw.read1(CHUNK_BYTES)
    except (Urllib3Error, OSError) as error:  # the connection broke: resume from what was written
        raise requests.exceptions.ChunkedEncodingError(error) from None


def _content_range_start(value: str) -> int | None:
    match = re.match(r"bytes (\d+)-", value)
    return int(match[1]) if match else None


def _content_range_total(value: str) -> int | None:
    match = re.search(r"/(\d+)$", value)
    return int(match[1]) if match else None


def _reason(error: Exception) -> str:
    text = str(error)
    if isinstance(error, (_ServerError, _Incomplete)):
        return text
    # urllib3 nests the useful part ("Connection refused", "Name or service not known") deep inside
    match = re.search(r"\[Errno -?\d+\] ([^')\]]+)", text)
    return (match[1] if match else f"{type(error).__name__}: {text}")[:200]


# --------------------------------------------------------------------------- recipes


def remote_files(recipe: Recipe) -> list[tuple[str, str, RemoteFile]]:
    """Every :class:`RemoteFile` of a recipe as (area name, kind, file); kind is osm/population/counts/elevation."""
    found = []
    for area in recipe.areas:
        for kind, source in _area_sources(area):
            if isinstance(source, RemoteFile):
                found.append((area.name, kind, source))
    return found


def _area_sources(area: Area) -> list[tuple[str, Any]]:
    sources: list[tuple[str, Any]] = []
    if area.osm is not None:
        sources.append(("osm", area.osm))
    if area.population is not None:
        sources.append(("population", area.population.path))
        if area.population.counts is not None:
            sources.append(("counts", area.population.counts))
    if area.elevation is not None:
        sources.extend(("elevation", p) for p in area.elevation.paths)
    return sources


def fetch_area(area: Area, options: FetchOptions | None = None, *, recipe_path: str = "") -> tuple[Area, dict[str, str]]:
    """The area with every remote source replaced by a local path.

    Returns
    -------
    (Area, dict) : the resolved area, and local path -> URL for the remote ones
    (the manifest records both).
    """
    urls: dict[str, str] = {}
    where = f"recipe {recipe_path}: area {area.name}" if recipe_path else f"area {area.name}"

    def local(source: Any, kind: str) -> Any:
        if not isinstance(source, RemoteFile):
            return source
        path = str(fetch(source, options, where=f"{where} ({kind})"))
        urls[path] = source.url
        return path

    changes: dict[str, Any] = {}
    if area.osm is not None:
        changes["osm"] = local(area.osm, "osm")
    if area.population is not None:
        population = area.population
        changes["population"] = dataclasses.replace(
            population,
            path=local(population.path, "population"),
            counts=None if population.counts is None else local(population.counts, "counts"),
        )
    if area.elevation is not None:
        changes["elevation"] = ElevationSource(tuple(local(p, "elevation") for p in area.elevation.paths))
    return dataclasses.replace(area, **changes), urls
