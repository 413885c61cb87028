import os
import sys

sys.path.insert(0, os.path.dirname(__file__))

from sampling._warp import init_warp  # noqa: E402

init_warp()
