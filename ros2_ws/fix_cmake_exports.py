"""Rewrite the build machine's Python paths baked into the ROS wheels' CMake exports.

The wheels were built with CPython at /opt/python/cp311-cp311; their `share/*/cmake/*.cmake`
files name its include directory and numpy's. CMake stops on non-existent include paths, so
they are replaced by this interpreter's. Idempotent: files already fixed are left alone.
"""
import pathlib
import sys
import sysconfig

import numpy

BUILD_PREFIX = '/opt/python/cp311-cp311'
BUILD_PYTHON_INCLUDE = BUILD_PREFIX + '/include/python3.11'
BUILD_NUMPY_INCLUDE = BUILD_PREFIX + '/lib/python3.11/site-packages/numpy/_core/include'


def main(venv: str) -> int:
    replacements = {
        BUILD_PYTHON_INCLUDE: sysconfig.get_paths()['include'],
        BUILD_NUMPY_INCLUDE: numpy.get_include(),
    }
    fixed = 0
    for path in pathlib.Path(venv, 'share').glob('*/cmake/*.cmake'):
        text = path.read_text()
        if BUILD_PREFIX not in text:
            continue
        for old, new in replacements.items():
            text = text.replace(old, new)
        if BUILD_PREFIX in text:
            print(f'fix_cmake_exports: unknown build path left in {path}', file=sys.stderr)
            return 1
        path.write_text(text)
        fixed += 1
    if fixed:
        print(f'fix_cmake_exports: rewrote {fixed} CMake export files', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1]))
