import pathlib
import sys

# The test helpers and fixture generators sit beside the tests.
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
