"""The library's layers: the generic MADDPG pieces (sb3_mat.common, sb3_mat.policies, sb3_mat.mat) import nothing of
the UAV application or the command line, so MAT serves any PettingZoo env."""

import subprocess
import sys


def test_the_generic_layers_do_not_import_the_application():
    code = (
        "import sys; import sb3_mat.mat, sb3_mat.common.vec_env, sb3_mat.common.evaluation, sb3_mat.policies; "
        "print(sorted({m.split('.')[1] for m in sys.modules if m.startswith('sb3_mat.') and m.count('.') >= 1}))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "['common', 'mat', 'policies', 'version']"
