"""Start-up: what the command line imports before it does any work.

Each check runs in a fresh interpreter (``sys.modules`` of the test process is full of
everything), and asserts on the modules loaded, not on times: timings are in
experiments/bench_cli.py.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from legocp import cli

HEAVY = ("numpy", "scipy", "ortools", "matplotlib", "trimesh", "pandas", "numba")


def loaded_after(code: str) -> set[str]:
    """Top-level package names in sys.modules after running ``code`` in a fresh process."""
    probe = (f"import sys\n{code}\n"
             "import json; print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize("argv", [["--help"], ["solve", "--help"], ["prove", "--help"],
                                  ["render", "--help"], ["bench", "--help"], ["--version"]])
def test_help_imports_nothing_heavy(argv):
    code = ("import contextlib, io\nfrom legocp.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    try: main({argv!r})\n"
            "    except SystemExit: pass")
    assert not loaded_after(code) & set(HEAVY)


def test_importing_the_cli_imports_nothing_heavy():
    assert not loaded_after("import legocp.cli") & set(HEAVY)


def test_a_solve_loads_neither_pandas_nor_matplotlib(tmp_path):
    path = tmp_path / "box.npy"
    np.save(path, np.ones((6, 6, 3), dtype=bool))
    code = ("import contextlib, io\nfrom legocp.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    assert main(['solve', {str(path)!r}, '--json', '--warm', 'none']) == 0")
    loaded = loaded_after(code)
    assert "ortools" in loaded  # a CP-SAT model was solved...
    assert not loaded & {"pandas", "matplotlib", "trimesh"}  # ...without these


def modules_after(code: str) -> set[str]:
    """Every module name in sys.modules after running ``code`` in a fresh process."""
    probe = (f"import sys\n{code}\n"
             "import json; print(json.dumps(sorted(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


def solve_code(path, *options: str) -> str:
    return ("import contextlib, io\nfrom legocp.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    assert main(['solve', {str(path)!r}, '--json', *{list(options)!r}]) in (0, 3)")


@pytest.mark.parametrize("windows", [(), ("--max-windows", "3", "--time-limit", "100")])
def test_a_solve_does_its_graph_work_without_scipy(tmp_path, windows):
    # components, connectivity, labelling, surfaces, bounds and the CP-SAT windows' groups
    # run in legocp._kernels and numpy: without the stability analysis a solve imports
    # none of scipy's heavy parts
    path = tmp_path / "box.npy"
    vox = np.ones((8, 6, 3), dtype=bool)
    vox[3:5, 2:4, 1:] = False
    np.save(path, vox)
    loaded = modules_after(solve_code(path, "--no-physics", *windows))
    assert "legocp.bounds" in loaded and "legocp.metrics" in loaded  # it bounded, measured
    if windows:
        assert "legocp.exact.window" in loaded  # CP-SAT windows were built
    scipy = {m for m in loaded if m.split(".")[0] == "scipy"}
    assert not {m for m in scipy if m.startswith(("scipy.ndimage", "scipy.sparse.csgraph",
                                                  "scipy.sparse.linalg", "scipy.linalg",
                                                  "scipy.optimize"))}
    # scipy.sparse itself only through legocp.physics (legocp.cost reads its brick masses)
    assert not scipy or "legocp.physics" in loaded


def test_only_a_mesh_input_loads_ndimage(tmp_path):
    # (the stability analysis, legocp.physics, has scipy.sparse work of its own)
    path = tmp_path / "box.npy"
    np.save(path, np.ones((6, 6, 3), dtype=bool))
    assert not {m for m in modules_after(solve_code(path)) if m.startswith("scipy.ndimage")}


def test_cp_model_without_pandas_leaves_the_real_pandas_importable():
    code = ("from legocp.cpsat import cp_model\nassert 'pandas' not in sys.modules\n"
            "try:\n    import pandas\nexcept ImportError:\n    pass\n"
            "else:\n    assert hasattr(pandas, 'read_csv'), 'the stand-in leaked'")
    loaded_after(code)


def test_hard_coded_solve_choices_match_the_registries():
    from legocp.exact.whole import MAX_WHOLE_VOXELS
    from legocp.solve import WARM_CHOICES, WINDOW_SOLVERS

    assert tuple(cli.WARM_CHOICES) == tuple(WARM_CHOICES)
    assert sorted(cli.WINDOW_CHOICES) == sorted(WINDOW_SOLVERS)
    assert cli.MAX_WHOLE_VOXELS == MAX_WHOLE_VOXELS


def test_hard_coded_bench_choices_match_the_registries():
    from legocp.bench import jobs
    from legocp.cli import bench

    assert bench.METHODS == tuple(jobs.METHODS)
    assert bench.DEFAULT_METHODS == tuple(jobs.DEFAULT_METHODS)
    assert bench.DEFAULT_RESOLUTIONS == tuple(jobs.DEFAULT_RESOLUTIONS)
    assert bench.EXECUTORS == tuple(jobs.EXECUTORS)
    assert bench.DEFAULT_JOB_TIMEOUT == jobs.DEFAULT_JOB_TIMEOUT


def test_the_partial_parser_parses_like_the_whole_one():
    argv = ["solve", "x.npy", "--seed", "3", "--max-windows", "20", "--json"]
    whole = vars(cli.build_parser().parse_args(argv))
    part = vars(cli.build_parser(cli._named_command(argv)).parse_args(argv))
    assert whole == part
    assert cli._named_command(["--help"]) == ""
    assert cli._named_command(["-h", "bench"]) == "bench"


# ---------------------------------------------------------------------------------------
# large inputs (legocp.limits): checked before any work, like the imports above


def test_limits_imports_nothing_heavy():
    assert not loaded_after("import legocp.limits") & set(HEAVY)


def test_estimate_grows_with_the_voxels_and_is_refused_above_the_limit():
    from legocp import limits

    small, big = limits.estimate(10_000), limits.estimate(27_000_000)
    assert small.mib < big.mib and small.seconds < big.seconds
    assert limits.check_size(10_000, limit_mib=1e6) == small
    with pytest.raises(limits.TooLarge, match="--force"):
        limits.check_size(27_000_000, limit_mib=1000)
    assert limits.check_size(27_000_000, limit_mib=1000, force=True) == big
    warned = []
    limits.check_size(limits.WARN_VOXELS + 1, limit_mib=1e9, warn=warned.append)
    limits.check_size(limits.WARN_VOXELS, limit_mib=1e9, warn=warned.append)
    assert len(warned) == 1 and "GiB" in warned[0]


def test_solve_refuses_a_grid_above_the_memory_limit_in_one_line(tmp_path, monkeypatch,
                                                                  capsys):
    from legocp import limits

    path = tmp_path / "box.npy"
    np.save(path, np.ones((8, 8, 4), dtype=bool))
    monkeypatch.setattr(limits, "memory_limit_mib", lambda: 1.0)  # 1 MiB to spare
    assert cli.main(["solve", str(path), "--json"]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--force" in err[0]
    assert cli.main(["solve", str(path), "--json", "--force", "--fast"]) == cli.EXIT_OK


def test_a_large_grid_gets_a_warning_before_the_solve(tmp_path, monkeypatch, capsys):
    from legocp import limits

    path = tmp_path / "box.npy"
    np.save(path, np.ones((8, 8, 4), dtype=bool))
    monkeypatch.setattr(limits, "WARN_VOXELS", 100)
    assert cli.main(["solve", str(path), "--json", "--fast"]) == cli.EXIT_OK
    assert "large input: 256 voxels" in capsys.readouterr().err


def test_the_stability_analysis_counts_in_the_estimate():
    from legocp import limits

    n = 27_000_000
    assert limits.estimate(n).mib > limits.estimate(n, physics=False).mib
    limit = (limits.estimate(n).mib + limits.estimate(n, physics=False).mib) / 2
    with pytest.raises(limits.TooLarge, match="--no-physics"):
        limits.check_size(n, limit_mib=limit)
    limits.check_size(n, limit_mib=limit, physics=False)


# ---------------------------------------------------------------------------------------
# what a --fast solve and the light commands load (module names, not times)

#: Never loaded by a solve of a voxel grid, with or without the stability analysis.
NOT_IN_A_SOLVE = ("networkx", "trimesh", "matplotlib", "pandas", "PIL", "numba",
                  "scipy.ndimage", "scipy.sparse.csgraph", "scipy.optimize", "scipy.stats",
                  "legocp.mesh", "legocp.render", "legocp.export", "legocp.instructions",
                  "legocp.bench", "legocp.hollow", "legocp.stable", "legocp.certificate")


def command_and_modules(argv: list[str]) -> tuple[dict | None, set[str]]:
    """The last JSON line ``legocp argv`` prints (None without one) and every module in
    sys.modules after it, run in a fresh process."""
    code = ("import contextlib, io\nfrom legocp.cli import main\nout = io.StringIO()\n"
            "with contextlib.redirect_stdout(out):\n"
            f"    rc = main({argv!r})\n"
            "lines = out.getvalue().strip().splitlines()\n"
            "print(lines[-1] if lines and lines[-1].startswith('{') else 'null')")
    probe = (f"import sys\n{code}\n"
             "import json; print(json.dumps(sorted(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    *_, line, modules = out.stdout.strip().splitlines()
    return json.loads(line), set(json.loads(modules))


def loaded(modules: set[str], prefix: str) -> bool:
    return any(m == prefix or m.startswith(prefix + ".") for m in modules)


def test_a_fast_solve_of_the_bundled_model_loads_only_what_it_uses():
    rec, modules = command_and_modules(["solve", "--fast", "--json"])
    assert rec["valid"] and rec["stable"] is not None  # it solved, bounded and analysed
    assert not [m for m in NOT_IN_A_SOLVE if loaded(modules, m)]
    # OR-Tools only when a CP-SAT model was built (a window, a per-layer bound)
    if not rec["windows_tried"] and not loaded(modules, "legocp.cpsat"):
        assert not loaded(modules, "ortools")
    # the bundled model stands: the exact maximin (Clarabel, on legocp.physics.csc's numpy
    # matrices) decides it, and no scipy is loaded at all; scipy.sparse and its
    # factorisation come only with the interior point method (larger or unstable layouts)
    assert rec["physics_method"] == "maximin" and rec["utilisation_kind"] == "exact"
    assert not loaded(modules, "legocp.physics.ipm")
    assert not loaded(modules, "scipy")


@pytest.mark.parametrize("argv", [["verify", "{cert}", "--json"],
                                  ["export", "{layout}", "--bom", "{tmp}/parts.csv"]])
def test_verify_and_export_load_no_solver(tmp_path, argv):
    # two voxels no brick joins: an islands certificate, checked without a solver
    vox = np.zeros((3, 3, 3), dtype=bool)
    vox[0, 0, 0] = vox[2, 2, 2] = True
    np.save(tmp_path / "two.npy", vox)
    cert, layout = tmp_path / "cert.json", tmp_path / "box.json"
    assert cli.main(["prove", str(tmp_path / "two.npy"), "--out", str(cert), "--quiet"]) == 4
    np.save(tmp_path / "box.npy", np.ones((4, 4, 2), dtype=bool))
    assert cli.main(["solve", str(tmp_path / "box.npy"), "--fast", "--out", str(layout),
                     "--quiet", "--no-physics"]) == 0
    _, modules = command_and_modules(
        [a.format(cert=cert, layout=layout, tmp=tmp_path) for a in argv])
    assert not [m for m in ("ortools", "scipy", "highspy", "clarabel", "networkx", "trimesh",
                            "matplotlib", "pandas", "PIL") if loaded(modules, m)]


def test_render_writes_its_png_without_matplotlib(tmp_path):
    # Pillow writes the picture and its caption; matplotlib's figure machinery (0.4 s of
    # start-up) is only for the benchmark's plots
    np.save(tmp_path / "box.npy", np.ones((4, 4, 2), dtype=bool))
    layout, png = tmp_path / "box.json", tmp_path / "box.png"
    assert cli.main(["solve", str(tmp_path / "box.npy"), "--fast", "--out", str(layout),
                     "--quiet", "--no-physics"]) == 0
    _, modules = command_and_modules(["render", str(layout), "--out", str(png)])
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert loaded(modules, "PIL") and not loaded(modules, "matplotlib")


#: What no command that reads a layout (render, analyze, instructions) loads: no solver
#: of tilings (OR-Tools, the warm start, the window search), no mesh library, no plots.
NOT_FOR_A_LAYOUT = ("ortools", "networkx", "trimesh", "matplotlib", "pandas", "numba",
                    "scipy.ndimage", "scipy.sparse.csgraph", "scipy.optimize", "scipy.stats",
                    "legocp.cpsat", "legocp.solve", "legocp.lns", "legocp.warm",
                    "legocp.retile", "legocp.bench", "legocp.hollow", "legocp.stable")


@pytest.fixture(scope="module")
def bundled_layout(tmp_path_factory):
    """The bundled model's ``--fast`` layout (it records its input: the checks re-read it)."""
    path = tmp_path_factory.mktemp("layout") / "spot.json"
    assert cli.main(["solve", "--fast", "--out", str(path), "--quiet", "--no-physics"]) == 0
    return path


@pytest.mark.parametrize("what", ["model", "layers"])
def test_render_loads_pillow_and_numpy_only(tmp_path, bundled_layout, what):
    # no stability analysis (only --heatmap of analyze draws forces), no numpy.ma (numpy's
    # unique imports it: legocp.arrays.unique instead), no scipy at all
    out = ["--out", str(tmp_path / "m.png")] if what == "model" else [
        "--layers", str(tmp_path / "layers")]
    _, modules = command_and_modules(["render", str(bundled_layout), *out])
    assert loaded(modules, "PIL") and loaded(modules, "legocp.render")
    assert not [m for m in (*NOT_FOR_A_LAYOUT, "scipy", "legocp.physics", "highspy",
                            "clarabel", "numpy.ma", "numpy.random", "legocp.instructions")
                if loaded(modules, m)]


def test_analyze_loads_the_physics_and_no_pictures(bundled_layout):
    # a standing layout of 227 bricks: the exact maximin (Clarabel) decides it, no scipy
    rec, modules = command_and_modules(["analyze", str(bundled_layout), "--json"])
    assert rec["stable"] is True and rec["physics_method"] == "maximin"
    assert loaded(modules, "legocp.physics")
    assert not [m for m in (*NOT_FOR_A_LAYOUT, "scipy", "PIL", "legocp.render",
                            "legocp.instructions", "legocp.physics.ipm")
                if loaded(modules, m)]


def test_instructions_load_no_solver_of_tilings(tmp_path, bundled_layout):
    # the booklet draws its pictures (Pillow, legocp.render) and checks each step's
    # stability (legocp.physics), nothing else
    _, modules = command_and_modules(["instructions", str(bundled_layout), "--out",
                                      str(tmp_path / "b.html")])
    assert (tmp_path / "b.html").stat().st_size > 0
    assert loaded(modules, "legocp.instructions") and loaded(modules, "legocp.render")
    assert not [m for m in NOT_FOR_A_LAYOUT if loaded(modules, m)]


# ---------------------------------------------------------------------------------------
# the command line's exit (legocp.cli._leave: os._exit after the atexit handlers)


def run_legocp(args: list[str], before: str = "", **kw) -> subprocess.CompletedProcess:
    """``legocp args`` as the console script runs it (``main()`` without arguments), with
    ``before`` run first in the same process."""
    code = f"import sys\n{before}\nfrom legocp.cli import main\nsys.exit(main())"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                          text=True, timeout=300, **kw)


def test_the_command_line_exit_keeps_the_code_the_output_and_the_atexit_handlers(tmp_path):
    vox = np.zeros((3, 3, 3), dtype=bool)
    vox[0, 0, 0] = vox[2, 2, 2] = True
    np.save(tmp_path / "two.npy", vox)
    out = tmp_path / "two.json"
    run = run_legocp(["solve", str(tmp_path / "two.npy"), "--fast", "--json", "--out",
                      str(out)],
                     before="import atexit\natexit.register(print, 'atexit ran', "
                            "file=sys.stderr)")
    assert run.returncode == cli.EXIT_UNBUILDABLE, run.stderr
    assert json.loads(run.stdout.strip().splitlines()[-1])["components"] == 2
    assert json.loads(out.read_text())["bricks"]
    assert run.stderr.strip().splitlines()[-1] == "atexit ran"


def test_the_command_line_exit_waits_for_a_working_thread(tmp_path):
    np.save(tmp_path / "box.npy", np.ones((4, 4, 2), dtype=bool))
    run = run_legocp(["solve", str(tmp_path / "box.npy"), "--fast", "--json",
                      "--no-physics"],
                     before="import threading, time\n"
                            "threading.Thread(target=lambda: (time.sleep(3), "
                            "print('thread done', file=sys.stderr))).start()")
    assert run.returncode == cli.EXIT_OK, run.stderr
    assert "thread done" in run.stderr
