"""Makes the repository's vins_py_tools package importable for the ROS checker nodes, which run under Debian's
python3 (rospy) and not in the tools venv. The nodes run from nodes/ or from their installed copies in
install/vins_py_tools/lib/vins_py_tools/; both lie inside the repository, so the sources are found by walking up.
"""
import os
import sys


def vins_py_tools_importable():
    d = os.path.dirname(os.path.realpath(__file__))
    while True:
        src = os.path.join(d, "src", "vins_py_tools")
        if os.path.isfile(os.path.join(src, "vins_py_tools", "eval", "align.py")):
            if src not in sys.path:
                sys.path.insert(0, src)
            return src
        parent = os.path.dirname(d)
        if parent == d:
            raise ImportError("no src/vins_py_tools above %s: the checker must run from the repository" % __file__)
        d = parent
