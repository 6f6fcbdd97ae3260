"""Sweeps: results per run, resumable, failures isolated, deterministic."""

import json

import numpy as np
import pytest

from rcsim.cli import main
from rcsim.config import ScenarioError
from rcsim.record import recorded_entities, recorded_views
from rcsim.study import StudySpec, load_study
from rcsim.sweep import load_runs, run_study

SMALL = {"runs": 6, "vehicles": 3, "mission_time_h": 20.0, "checkpoints_h": [5, 10, 20]}


def small_study(**extra) -> StudySpec:
    base = load_study("auv_basic").model_dump()
    base.update(SMALL)
    base["settings"] = [
        {"name": "rD_3", "sampler": {"r_d": 3.0}},
        {"name": "rD_15", "sampler": {"r_d": 15.0}},
    ]
    base.update(extra)
    return StudySpec.model_validate(base)


def test_sweep_writes_runs_table_figure_and_resumes(tmp_path):
    study = small_study()
    summary = run_study(study, tmp_path, batch=4, log=lambda m: None)
    assert summary["failures"] == 0
    runs = load_runs(tmp_path / "rD_3")
    assert runs["run"].tolist() == list(range(6))
    assert np.all((runs["kappa"] > 0) & (runs["kappa"] <= 1.0))  # a fraction of X
    row = summary["settings"]["rD_3"]
    assert row["hours"] == [5.0, 10.0, 20.0] and len(row["kappa_at_xi_0.9"]) == 3
    assert row["mean_tvd_to_final"][-1] == 0.0  # the final is its own reference
    assert (tmp_path / "curves.png").stat().st_size > 1000
    # Every checkpoint's κ with its 95 % interval over the runs, which holds it.
    for k, (lo, hi) in zip(row["kappa_at_xi_0.9"], row["kappa_at_xi_0.9_ci95"], strict=True):
        assert 0 < lo <= k <= hi <= 1
    table = (tmp_path / "table.md").read_text()
    assert "rD_15" in table and "| 5 h | 10 h | 20 h |" in table
    lo, hi = row["kappa_at_xi_0.9_ci95"][0]
    assert f"{row['kappa_at_xi_0.9'][0]:.4f} [{lo:.4f}, {hi:.4f}]" in table
    assert summary["compute"]["runs_computed"] == 12  # two settings × six runs, cold
    # Resume: delete two runs; only those are computed again, to the same numbers.
    before = (tmp_path / "rD_3" / "run_00002.npz").read_bytes()
    (tmp_path / "rD_3" / "run_00002.npz").unlink()
    (tmp_path / "rD_3" / "run_00005.npz").unlink()
    stamps = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "rD_3").glob("run_*.npz")}
    logs = []
    again_summary = run_study(study, tmp_path, batch=4, log=logs.append)
    assert again_summary["compute"]["runs_computed"] == 14  # the cost of all, summed
    assert any("4 runs done before, 2 to go" in m for m in logs)
    assert sum("done (" in m for m in logs) == 1  # one batch of the two missing runs
    for name, t in stamps.items():
        assert (tmp_path / "rD_3" / name).stat().st_mtime_ns == t  # untouched
    after = np.load(tmp_path / "rD_3" / "run_00002.npz")
    again = np.load(__import__("io").BytesIO(before))
    assert np.array_equal(after["final"], again["final"])


def test_a_failing_run_is_reported_and_the_others_finish(tmp_path, monkeypatch):
    import rcsim.sweep as sweep

    real = sweep.simulate

    def flaky(sampler, field, runs, *a, **k):
        if 3 in runs:
            raise RuntimeError("boom")
        return real(sampler, field, runs, *a, **k)

    monkeypatch.setattr(sweep, "simulate", flaky)
    summary = run_study(
        small_study(settings=[{"name": "base"}]), tmp_path, batch=4, log=lambda m: None
    )
    failures = json.loads((tmp_path / "failures.json").read_text())
    assert summary["failures"] == 1
    assert failures == [{"setting": "base", "run": 3, "seed": 0, "error": "RuntimeError: boom"}]
    assert sorted(load_runs(tmp_path / "base")["run"].tolist()) == [0, 1, 2, 4, 5]


def test_same_seed_same_results_and_the_cli(tmp_path, capsys):
    a = run_study(small_study(), tmp_path / "a", batch=6, log=lambda m: None)
    b = run_study(small_study(), tmp_path / "b", batch=2, log=lambda m: None)  # other batches
    assert a["settings"] == b["settings"]
    study = tmp_path / "s.yaml"
    study.write_text(
        "testbed: mcmc\nname: s\nruns: 2\nvehicles: 2\nmission_time_h: 5\ncheckpoints_h: [5]\n"
    )
    assert main(["sweep", str(study), "--out", str(tmp_path / "c"), "--quiet", "--record"]) == 0
    assert (tmp_path / "c" / "base" / "run_00001.npz").exists()
    entities = recorded_entities(tmp_path / "c" / "recording.rrd")
    for e in ("/base/field", "/base/chains", "/base/histogram", "/base/paths/1"):
        assert e in entities
    views = recorded_views(tmp_path / "c" / "recording.rrd")  # opens on the chains, field
    assert views["base: run 0 on the field"]["origin"] == "base"
    assert views["base: histogram"]["kind"] == "2D"


def test_bad_studies_are_refused_naming_the_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("testbed: mcmc\nname: bad\nsettings:\n  - {name: x, sampler: {r_d: 40}}\n")
    with pytest.raises(ScenarioError, match=r"settings\[x\]: sampler: .*Assumption 3\.5"):
        load_study(bad)
    bad.write_text("testbed: mcmc\nname: bad\nvehicels: 3\n")
    with pytest.raises(ScenarioError, match="vehicels: Extra inputs"):
        load_study(bad)


def test_ray_engine_gives_the_local_engine_s_results(tmp_path):
    pytest.importorskip("ray", reason="the ray extra is not installed")
    from rcsim.engines import RayEngine
    from rcsim.sweep import compute_batch

    study = small_study()
    local = run_study(study, tmp_path / "local", batch=3, log=lambda m: None)
    engine = RayEngine(compute_batch)
    try:
        remote = run_study(study, tmp_path / "ray", batch=2, log=lambda m: None, engine=engine)
    finally:
        engine.ray.shutdown()
    assert remote["settings"] == local["settings"]
    for r in range(study.runs):
        a = np.load(tmp_path / "local" / "rD_3" / f"run_{r:05d}.npz")
        b = np.load(tmp_path / "ray" / "rD_3" / f"run_{r:05d}.npz")
        assert np.array_equal(a["final"], b["final"])


def test_a_vmcmc_setting_runs_through_the_sweep(tmp_path):
    study = small_study(
        runs=1,
        vehicles=3,
        mission_time_h=1.0,
        checkpoints_h=[0.5, 1.0],
        domain={"kind": "disc", "radius": 300.0},
        settings=[{"name": "vmcmc", "sampler": {"virtual": {"bases": 180}}}],
    )
    summary = run_study(study, tmp_path, log=lambda m: None)
    row = summary["settings"]["vmcmc"]
    assert summary["failures"] == 0 and row["runs"] == 1
    assert row["mean_sample_gain"] is not None and row["mean_sample_gain"] > -1.0


def test_tvd_to_the_mean_distribution_when_asked(tmp_path):
    study = small_study(
        tvd_to_mean=True,
        settings=[{"name": "fixed", "field": {"sources": [[0, 250], [310, 450], [470, -320]]}}],
    )
    row = run_study(study, tmp_path, log=lambda m: None)["settings"]["fixed"]
    to_mean = row["mean_tvd_to_mean"]
    assert len(to_mean) == 3 and 0.0 < to_mean[-1] < to_mean[0] <= 1.0  # converging to it
    assert "histograms" in np.load(tmp_path / "fixed" / "run_00000.npz").files


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("field: {sources: [[0, 0], [2000, 0], [10, 10]]}",
         r"field\.sources\[1\]: \(2000\.0, 0\.0\) lies outside the domain"),
        ("field: {weights: [0.3, 1.5]}", r"field\.weights\[1\]: .*less than or equal to 1"),
        ("field: {weights: [0.3, 0.0]}", r"field\.weights\[1\]: .*greater than 0"),
        ("field: {weights: [0.3, 0.7], sources: [[0, 0], [10, 10], [20, 20]]}",
         r"field\.sources: 3 sources for 2 weights"),
        ("field: {kind: exponential}", r"field\.rates: an exponential field needs a rate"),
        ("field: {kind: exponential, rates: [0.1]}", r"field\.rates: 1 rates for 3 weights"),
        ("mission_time_h: 0.001", r"mission_time_h.*0\.001 h is 0\.18 steps"),
        ("domain: {kind: rectangle}", r"domain\.bounds: a rectangle needs"),
        ("domain: {kind: rectangle, bounds: [0, -1, 0, 1]}", r"domain\.bounds: .*empty rect"),
    ],
)  # fmt: skip
def test_a_study_the_engine_cannot_run_is_refused_at_load_naming_the_field(tmp_path, body, message):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"testbed: mcmc\nname: bad\n{body}\n")
    with pytest.raises(ScenarioError, match=message):
        load_study(bad)


def test_batch_and_runs_below_one_are_refused_by_the_command_line(tmp_path, capsys):
    for option in ("--batch", "--runs"):
        with pytest.raises(SystemExit) as e:
            main(["sweep", "auv_basic", "--out", str(tmp_path / "x"), option, "0"])
        assert e.value.code == 2
        assert f"{option}: 0: must be at least 1" in capsys.readouterr().err


def test_the_maximiser_is_the_fields_global_maximum_where_sources_overlap():
    """Two sources of 0.6 30 m apart make one peak of 0.96 between them, above the lone
    0.9 source: κ is measured against that bin, not the strongest centre's."""
    from controllers.mcmc.fields import ExponentialSources, GaussianSources

    f = GaussianSources(np.array([[0.0, 0.0], [30.0, 0.0], [500.0, 500.0]]),
                        np.array([0.6, 0.6, 0.9]), 0.001)  # fmt: skip
    top = f.maximiser()
    assert np.allclose(top, [15.0, 0.0], atol=1e-6) and f(top[None])[0] > 0.95
    grid = np.stack(np.meshgrid(np.linspace(-50, 600, 651), np.linspace(-50, 600, 651)), -1)
    assert f(top[None])[0] >= f(grid.reshape(-1, 2)).max() - 1e-9  # no point higher
    far = GaussianSources(np.array([[0.0, 0.0], [400.0, 0.0]]), np.array([0.6, 0.9]), 0.001)
    assert np.allclose(far.maximiser(), [400.0, 0.0], atol=1e-3)  # apart: the strongest
    e = ExponentialSources(np.array([[0.0, 0.0], [10.0, 0.0], [200.0, 0.0]]),
                           np.array([0.5, 0.5, 0.8]), np.array([0.01, 0.01, 0.1]))  # fmt: skip
    assert np.allclose(e.maximiser(), [0.0, 0.0]) or np.allclose(e.maximiser(), [10.0, 0.0])


def test_a_folder_resumes_only_its_own_study(tmp_path):
    from rcsim.config import ScenarioError

    run_study(small_study(runs=2), tmp_path, batch=2, log=lambda m: None)
    more = run_study(small_study(runs=3), tmp_path, batch=2, log=lambda m: None)
    assert more["compute"]["runs_computed"] == 6  # 2 × 2 cold, then one more of each
    assert more["settings"]["rD_3"]["runs"] == 3
    # Fewer runs: the folder's extra run is not this study's, and is left out.
    fewer = run_study(small_study(runs=2), tmp_path, batch=2, log=lambda m: None)
    assert fewer["compute"]["runs_computed"] == 6 and fewer["settings"]["rD_3"]["runs"] == 2
    # Other checkpoints: the finished runs hold the old ones, so the folder is refused.
    with pytest.raises(ScenarioError, match=r"different study \(checkpoints_h changed\)"):
        run_study(small_study(runs=3, checkpoints_h=[5, 20]), tmp_path, log=lambda m: None)
    with pytest.raises(ScenarioError, match=r"seed changed"):
        run_study(small_study(runs=3, seed=99), tmp_path, log=lambda m: None)
