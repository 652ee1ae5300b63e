"""Fuzz rigcheck's loaders: ``python scripts/fuzz.py --target gltf --minutes 10 [--seed S] [--out DIR]``.

The harness is ``rigcheck.testing.fuzz`` (its docstring says what a failure is); see CONTRIBUTING.md,
"Fuzzing".
"""

import sys

from rigcheck.testing.fuzz import main

if __name__ == "__main__":
    sys.exit(main())
