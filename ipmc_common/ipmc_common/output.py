"""Output folders of the CLIs (pure): a folder that cannot take the results is found before
anything runs, and a write that fails later is said with its path and cause, never as a
traceback.

    out = output_folder(args.out, check_only=args.check)   # ConfigError naming path, cause
    with writes_reported('tune'):                          # OSError -> message, exit 2
        ...write files...
"""
import contextlib
import errno
import os
import pathlib
import sys

from .errors import ConfigError

PROBE_BYTES = 64 * 1024      # a full disk shows when this much cannot be written


def output_folder(path, check_only: bool = False) -> pathlib.Path:
    """The folder, created and tried with a small write; with check_only nothing is made:
    it must be (or be creatable in) a writable folder."""
    path = pathlib.Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"output folder '{path}' is a file, not a folder")
    if check_only:
        existing = next(p for p in (path, *path.parents) if p.exists())
        if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
            raise ConfigError(f"output folder '{path}': '{existing}' is not a writable folder")
        return path
    probe = path / '.write_probe'
    try:
        path.mkdir(parents=True, exist_ok=True)
        with open(probe, 'wb') as f:
            f.write(b'\0' * PROBE_BYTES)
            f.flush()
            os.fsync(f.fileno())
    except OSError as err:
        cause = 'the disk is full' if err.errno == errno.ENOSPC else err.strerror
        raise ConfigError(f"output folder '{path}' cannot take the results: {cause}") from err
    finally:
        with contextlib.suppress(OSError):
            probe.unlink()
    return path


@contextlib.contextmanager
def writes_reported(prog: str):
    """An OSError inside (a folder gone read-only, a disk filled meanwhile) is printed with
    its path and cause, and the CLI exits with 2."""
    try:
        yield
    except OSError as err:
        cause = 'the disk is full' if err.errno == errno.ENOSPC else err.strerror
        where = f" '{err.filename}'" if err.filename else ''
        print(f'{prog}: cannot write{where}: {cause}', file=sys.stderr)
        raise SystemExit(2) from None
