"""Generated code gives the numbers of sympy's own evaluation of the result's expressions
(and of dimsym's base regressor), in every language that can be run here."""
import ctypes
import importlib.util
import re
import shutil
import subprocess

import numpy as np
import pytest
import sympy as sp
from test_regressor import analysed

import dimsym
from dimsym.codegen import generate
from dimsym.numeric.loops import closed_samples
from dimsym.numeric.model import build_model
from dimsym.numeric.observation import random_samples
from dimsym.numeric.regressor import base_regressor, base_values

from conftest import CASES

CASES_UNDER_TEST = ["puma560.yaml", "scara_friction.yaml", "fivebar.yaml"]


def sympy_base_values(result, phi, geometry):
    """phi_b by substituting into each expression (independent of cse and the printers)."""
    values = {sp.Symbol(n): v for n, v in zip(result.mechanism.parameter_names, phi)}
    values.update({sp.Symbol(n): v for n, v in geometry.items()})
    return np.array([float(p.expression.xreplace(values)) for p in result.base_parameters])


def random_geometry(result, rng):
    return {n: v * rng.uniform(0.7, 1.3) for n, v in result.mechanism.geometry.items()}


def write(files, folder):
    for name, text in files.items():
        (folder / name).write_text(text)


def import_file(path):
    spec = importlib.util.spec_from_file_location(f"generated_{abs(hash(str(path)))}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("case", CASES_UNDER_TEST)
@pytest.mark.parametrize("constants", ["args", "baked"])
def test_python_matches_sympy(tmp_path, case, constants):
    result = analysed(case)
    write(generate(result, "python", constants), tmp_path)
    module = import_file(tmp_path / "base_parameters.py")
    rng = np.random.default_rng(7)
    for _ in range(3):
        phi = rng.standard_normal(result.n_standard)
        geometry = random_geometry(result, rng) if constants == "args" else result.mechanism.geometry
        c = [geometry[n] for n in module.CONSTANTS]
        args = (c,) if constants == "args" else ()
        expected = sympy_base_values(result, phi, geometry)
        np.testing.assert_allclose(module.base_parameters(phi, *args), expected, rtol=1e-12, atol=1e-12)
        K = module.coefficient_matrix(*args)
        np.testing.assert_allclose(K @ phi, expected, rtol=1e-12, atol=1e-12)
        phi_b = rng.standard_normal(result.n_base)
        inverse = module.standard_from_base(phi_b, *args)
        np.testing.assert_allclose(inverse, np.linalg.pinv(K) @ phi_b, rtol=1e-8, atol=1e-10)
    assert list(module.BASE) == [p.name for p in result.base_parameters]


def c_library(tmp_path, files):
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler (cc/gcc) on this machine: the generated C was not compiled")
    write(files, tmp_path)
    lib = tmp_path / "libbase.so"
    subprocess.run([compiler, "-std=c99", "-Wall", "-Werror", "-O1", "-shared", "-fPIC", "-o", str(lib),
                    str(tmp_path / "base_parameters.c"), "-lm"], check=True, capture_output=True, text=True)
    return ctypes.CDLL(str(lib))


def doubles(values):
    values = np.ascontiguousarray(values, dtype=float)
    return values, values.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


@pytest.mark.parametrize("case", CASES_UNDER_TEST)
@pytest.mark.parametrize("constants", ["args", "baked"])
def test_c_compiles_and_matches_sympy(tmp_path, case, constants):
    result = analysed(case)
    lib = c_library(tmp_path, generate(result, "c", constants))
    rng = np.random.default_rng(11)
    names = list(result.mechanism.geometry)
    for _ in range(3):
        geometry = random_geometry(result, rng) if constants == "args" else result.mechanism.geometry
        c = [doubles([geometry[n] for n in names])[1]] if constants == "args" else []
        phi = rng.standard_normal(result.n_standard)
        out, out_ptr = doubles(np.zeros(result.n_base))
        lib.base_parameters(doubles(phi)[1], *c, out_ptr)
        np.testing.assert_allclose(out, sympy_base_values(result, phi, geometry), rtol=1e-12, atol=1e-12)
        K, K_ptr = doubles(np.zeros(result.n_base * result.n_standard))
        lib.coefficient_matrix(*c, K_ptr)
        K = K.reshape(result.n_base, result.n_standard)
        phi_b = rng.standard_normal(result.n_base)
        back, back_ptr = doubles(np.zeros(result.n_standard))
        assert lib.standard_from_base(doubles(phi_b)[1], *c, back_ptr) == 0
        np.testing.assert_allclose(back, np.linalg.pinv(K) @ phi_b, rtol=1e-7, atol=1e-9)


def balanced(text: str) -> bool:
    depth = {"(": 0, "[": 0}
    close = {")": "(", "]": "["}
    for ch in re.sub(r"#.*|%.*|\"[^\"]*\"", "", text):
        if ch in depth:
            depth[ch] += 1
        elif ch in close:
            depth[close[ch]] -= 1
            if depth[close[ch]] < 0:
                return False
    return all(v == 0 for v in depth.values())


def block_structure_ok(text: str, openers: tuple[str, ...]) -> bool:
    """Every block opener has its `end` (one statement a line in the generated files)."""
    lines = [line.split("#")[0].split("%")[0].strip() for line in text.splitlines()]
    opened = sum(1 for line in lines if line.split("(")[0].split(" ")[0] in openers)
    ends = sum(1 for line in lines if line == "end" or line.startswith("end #") or line == "end # module")
    return opened == ends


def literal(value) -> str:
    """A number as MATLAB and Julia read it: repr of a Python float (numpy 2's repr of its own
    scalars is 'np.float64(...)', which neither language reads)."""
    return repr(float(value))


@pytest.mark.parametrize("constants", ["args", "baked"])
def test_matlab_files_are_well_formed_and_run_in_octave_if_present(tmp_path, constants):
    result = analysed("puma560.yaml")
    files = generate(result, "matlab", constants)
    assert sorted(files) == ["base_parameters.m", "coefficient_matrix.m", "standard_from_base.m"]
    for name, text in files.items():
        assert text.startswith("function ") and name[:-2] in text.splitlines()[0]
        assert balanced(text) and block_structure_ok(text, ("function",))
        assert not re.search(r"\bphi\[|\bc\[", text), "MATLAB indexes with ()"
    octave = shutil.which("octave-cli") or shutil.which("octave")
    if octave is None:
        pytest.skip("octave not installed: the MATLAB files were checked for structure only")
    write(files, tmp_path)
    rng = np.random.default_rng(3)
    phi = rng.standard_normal(result.n_standard)
    c = ",".join(literal(v) for v in result.mechanism.geometry.values())
    call = f"base_parameters([{','.join(map(literal, phi))}]{', [' + c + ']' if constants == 'args' else ''})"
    out = subprocess.run([octave, "--no-gui", "-q", "--eval", f"format long; disp({call})"], cwd=tmp_path,
                         capture_output=True, text=True, check=True).stdout
    got = np.array([float(x) for x in out.split()])
    np.testing.assert_allclose(got, sympy_base_values(result, phi, result.mechanism.geometry), rtol=1e-9)


@pytest.mark.parametrize("constants", ["args", "baked"])
def test_julia_file_is_well_formed_and_runs_if_julia_is_present(tmp_path, constants):
    result = analysed("puma560.yaml")
    text = generate(result, "julia", constants)["base_parameters.jl"]
    assert balanced(text) and block_structure_ok(text, ("function", "module"))
    assert not re.search(r"\bphi\(|\bc\(", text), "Julia indexes with []"
    julia = shutil.which("julia")
    if julia is None:
        pytest.skip("julia not installed: the Julia file was checked for structure only")
    (tmp_path / "base_parameters.jl").write_text(text)
    phi = np.random.default_rng(3).standard_normal(result.n_standard)
    c = ", [" + ",".join(literal(v) for v in result.mechanism.geometry.values()) + "]" if constants == "args" else ""
    script = (f'include("base_parameters.jl"); using .DimsymBaseParameters; '
              f'foreach(println, base_parameters([{",".join(map(literal, phi))}]{c}))')
    out = subprocess.run([julia, "-e", script], cwd=tmp_path, capture_output=True, text=True, check=True).stdout
    np.testing.assert_allclose([float(x) for x in out.split()],
                               sympy_base_values(result, phi, result.mechanism.geometry), rtol=1e-9)


def test_a_constant_named_like_a_keyword_is_renamed(write_case, tmp_path):
    import dimsym
    result = dimsym.analyze(write_case("""\
name: keyword lengths
convention: mdh
gravity: [0, -9.81, 0]
lengths: {double: 0.5, end: 0.4}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0,  theta: q, d: 0}
  - {name: "2", parent: "1",  joint: revolute, alpha: 0, a: double, theta: q, d: 0}
  - {name: "3", parent: "2",  joint: revolute, alpha: 0, a: end, theta: q, d: 0}
"""))
    lib = c_library(tmp_path, generate(result, "c", "args"))
    phi = np.random.default_rng(0).standard_normal(result.n_standard)
    out, ptr = doubles(np.zeros(result.n_base))
    lib.base_parameters(doubles(phi)[1], doubles([0.5, 0.4])[1], ptr)
    np.testing.assert_allclose(out, sympy_base_values(result, phi, result.mechanism.geometry), rtol=1e-12)
    assert "end_ = c(" in generate(result, "matlab", "args")["base_parameters.m"]


HOSTILE_NAME = ('x """ + str(open(__file__ + ".ran", "w")) + """ */ int pwned = 1; /* \\input{x} % # =# '
                "\\n next line")


def test_a_mechanism_name_cannot_end_a_comment_of_the_generated_code(write_case, tmp_path):
    """The mechanism's name (free text of the file) goes into each generated file's header: one
    that closed the Python docstring ran its code at import, and one with */ put code into the
    C files. Now the Python module imports without running it, and in every language the name
    is one line holding none of the characters that end a comment or string."""
    import yaml
    result = dimsym.analyze(write_case(yaml.safe_dump({
        "name": HOSTILE_NAME, "convention": "mdh", "lengths": {"L1": 0.3},
        "bodies": [{"name": "1", "parent": "base", "joint": "revolute", "alpha": 0, "a": 0, "theta": "q", "d": 0},
                   {"name": "2", "parent": "1", "joint": "revolute", "alpha": 0, "a": "L1", "theta": "q", "d": 0}]})))
    for language in ("python", "c", "matlab", "julia"):
        files = generate(result, language, "args")
        for text in files.values():
            line = next((x for x in text.splitlines() if "from x" in x or "regressor of x" in x), None)
            name = re.split(r"(?:from|regressor of) x", line, maxsplit=1)[-1] if line else ""
            assert not re.search(r'"|\*/|/\*|\\|#|%|=', name.split(", written by")[0]), line
        if language == "python":
            write(files, tmp_path)
            for name in files:
                import_file(tmp_path / name)
            assert not list(tmp_path.glob("*.ran"))


@pytest.mark.parametrize("case", ["puma560_friction.yaml", "torso_two_arms.yaml", "urdf/ur5_robot.urdf", "gripper"])
def test_generated_base_regressor_matches_dimsyms(tmp_path, case, write_case):
    """Also a URDF (joint axes along y and unaligned ones kept as they are) and a tree with
    couplings (the generated module applies them: q_B = k q_A + c, rows G^T W_tree)."""
    if case == "gripper":
        from test_coupled_trees import GRIPPER
        result = dimsym.analyze(write_case(GRIPPER.replace("axis: [1, 0, 0]}\n  - {name: inner",
                                                           "axis: [0.8, 0.6, 0]}\n  - {name: inner")
                                           .replace("ratio: -1}", "ratio: -1, offset: 0.2}")))
    else:
        result = analysed(case)
    write({"base_regressor.py": generate(result, "python")["base_regressor.py"]}, tmp_path)
    module = import_file(tmp_path / "base_regressor.py")
    Wb = base_regressor(result)
    model = build_model(result.mechanism)
    rows = [model.q_index(b) for b in Wb.coordinates]
    s = random_samples(model, 4, np.random.default_rng(2))
    for k in range(len(s)):
        args = (s.q[k][rows], s.v[k][rows], s.a[k][rows])
        np.testing.assert_allclose(module.base_regressor(*args), Wb(*args), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("case", ["torso_two_arms_friction.yaml", "gripper"])
def test_generated_base_regressor_of_a_floating_base_matches_dimsyms(tmp_path, write_case, case):
    """The two-armed torso and the mimic gripper on a floating base: free-flyer coordinates
    first, wrench rows first (the gripper's coupled joints applied by the generated module)."""
    from test_coupled_trees import GRIPPER

    from dimsym.io.mechanism import floating
    path = write_case(GRIPPER.replace("ratio: -1}", "ratio: -1, offset: 0.2}")) if case == "gripper" else CASES / case
    result = dimsym.analyze(floating(dimsym.load(path)))
    write({"base_regressor.py": generate(result, "python")["base_regressor.py"]}, tmp_path)
    module = import_file(tmp_path / "base_regressor.py")
    Wb = base_regressor(result)
    model = build_model(result.mechanism)
    q_rows = list(range(7)) + [model.q_index(b) for b in Wb.coordinates]
    v_rows = list(range(6)) + [model.v_index(b) for b in Wb.coordinates]
    s = random_samples(model, 4, np.random.default_rng(3))
    for k in range(len(s)):
        args = (s.q[k][q_rows], s.v[k][v_rows], s.a[k][v_rows])
        assert module.base_regressor(*args).shape == (6 + len(Wb.coordinates), result.n_base)
        np.testing.assert_allclose(module.base_regressor(*args), Wb(*args), rtol=1e-12, atol=1e-12)


def test_generated_base_regressor_of_a_closed_loop_takes_tree_states_and_G(tmp_path):
    from test_observation import rnea_torque
    result = analysed("fourbar.yaml")
    write({"base_regressor.py": generate(result, "python")["base_regressor.py"]}, tmp_path)
    module = import_file(tmp_path / "base_regressor.py")
    model = build_model(result.mechanism)
    rng = np.random.default_rng(4)
    phi = rng.standard_normal(result.n_standard)
    s = closed_samples(model, 3, rng)
    for k in range(len(s)):
        tau = s.projection[k].T @ rnea_torque(model, phi, s.q[k], s.v[k], s.a[k])
        got = module.base_regressor(s.q[k], s.v[k], s.a[k], s.projection[k]) @ base_values(result, phi)
        np.testing.assert_allclose(got, tau, rtol=1e-9, atol=1e-9)
    with pytest.raises(ValueError):
        module.base_regressor(s.q[0], s.v[0], s.a[0])


def test_cli_writes_and_refuses_to_overwrite(tmp_path, capsys):
    from dimsym.cli import main

    from conftest import CASES
    out = tmp_path / "gen"
    assert main(["codegen", str(CASES / "planar3r.yaml"), "--lang", "c", "-o", str(out), "--constants", "baked"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["base_parameters.c", "base_parameters.h"]
    before = (out / "base_parameters.c").read_text()
    assert main(["codegen", str(CASES / "planar3r.yaml"), "--lang", "c", "-o", str(out)]) == 2
    assert "exists" in capsys.readouterr().err and (out / "base_parameters.c").read_text() == before
    assert main(["codegen", str(CASES / "planar3r.yaml"), "--lang", "c", "-o", str(out), "--force"]) == 0
    assert (out / "base_parameters.c").read_text() != before  # now with the constants as arguments


def test_codegen_takes_the_import_options_of_the_other_commands(tmp_path):
    """`codegen free.urdf --floating-base` (as `run` takes it): the generated regressor and
    parameter map give pinocchio's own free-flyer torques of the URDF's inertials."""
    pin = pytest.importorskip("pinocchio")
    from test_physics import FREE_URDF

    from dimsym.cli import main
    urdf, out = tmp_path / "free.urdf", tmp_path / "gen"
    urdf.write_text(FREE_URDF)
    assert main(["codegen", str(urdf), "--lang", "python", "-o", str(out), "--floating-base", "--keep-fixed",
                 "--merge-equal"]) == 0
    parameters, regressor = import_file(out / "base_parameters.py"), import_file(out / "base_regressor.py")
    model = pin.buildModelFromXML(FREE_URDF, pin.JointModelFreeFlyer())
    data, rng = model.createData(), np.random.default_rng(0)
    phi = np.concatenate([_standard(model.inertias[j]) for j in range(1, model.njoints)])
    origins = {"L_ja_x": 0.2, "L_ja_y": 0.1, "L_jb_x": 0.3, "L_jb_z": 0.05}  # FREE_URDF's joint origins
    phi_b = parameters.base_parameters(phi, [origins[n] for n in parameters.CONSTANTS])
    for _ in range(3):
        base = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))[:7]
        angles, v, a = rng.uniform(-3, 3, 2), *rng.standard_normal((2, 8))
        unit_circle = np.ravel([[np.cos(t), np.sin(t)] for t in angles])  # pinocchio's continuous joints
        np.testing.assert_allclose(regressor.base_regressor(np.r_[base, angles], v, a) @ phi_b,
                                   pin.rnea(model, data, np.r_[base, unit_circle], v, a), rtol=1e-9, atol=1e-9)


def _standard(inertia) -> list[float]:
    """XX XY XZ YY YZ ZZ MX MY MZ M of a pinocchio inertia, about the body origin."""
    m, c = inertia.mass, inertia.lever
    J = inertia.inertia + m * (c @ c * np.eye(3) - np.outer(c, c))
    return [J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2], *(m * c), m]
