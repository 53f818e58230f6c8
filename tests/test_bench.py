"""The benchmark script runs end to end on a tiny budget and ends with the ratio line."""

from __future__ import annotations

import re
import subprocess
import sys

from go1study import paths


def test_bench_env_prints_the_ratio_last():
    out = subprocess.run([sys.executable, str(paths.REPO_ROOT / "benchmarks" / "bench_env.py"),
                          "--steps", "50", "--repeats", "1"], capture_output=True, text=True, timeout=120, check=True)
    lines = out.stdout.strip().splitlines()
    assert re.fullmatch(r"ratio env/raw: \d+\.\d\d", lines[-1]), lines[-1]
    assert any(line.startswith("env steps/s") for line in lines)
    assert any(line.startswith("raw mj_step") for line in lines)


def test_bench_mpc_rtf_reports_each_planner():
    out = subprocess.run([sys.executable, str(paths.REPO_ROOT / "benchmarks" / "bench_mpc_rtf.py"),
                          "--duration", "0.05", "--threads", "1", "--push-start", "0.02", "--after-push", "0.03",
                          "--repeats", "2"],
                         capture_output=True, text=True, timeout=180, check=True)
    lines = out.stdout.strip().splitlines()
    assert len(lines) == 4 * 2 + 1, lines  # four presets x (walk, push), then the summary
    for line in lines[:-1]:
        m = re.search(r"real-time factor (\d+\.\d\d) \(median of 2, (\d+\.\d\d)-(\d+\.\d\d)\), \d+\.\d ms per "
                      r"replan \(longest \d+\.\d\), more than one round in \d+ % of replans", line)
        assert m, line
        assert float(m.group(2)) <= float(m.group(1)) <= float(m.group(3)), line
    assert sum(line.startswith("refined,") and "more than one round in 100 % of replans" in line for line in lines) == 2
    assert sum(line.startswith("tuned,") and "more than one round in 0 % of replans" in line for line in lines) == 2
    assert sum(line.startswith("study,") and "more than one round in 100 % of replans" in line for line in lines) == 2
    # The last line is the lower of the study planner's two median real-time factors.
    study = [float(re.search(r"real-time factor (\d+\.\d\d)", line).group(1)) for line in lines if line.startswith("study,")]
    m = re.fullmatch(r"study planner real-time factor: (\d+\.\d\d)", lines[-1])
    assert m, lines[-1]
    assert float(m.group(1)) == min(study)

def test_bench_mpc_rtf_names_a_bad_preset_list():
    script = str(paths.REPO_ROOT / "benchmarks" / "bench_mpc_rtf.py")
    out = subprocess.run([sys.executable, script, "--presets", "tuned"], capture_output=True, text=True, timeout=180)
    assert out.returncode == 2 and "--presets must include study" in out.stderr, out.stderr


def test_bench_planning_model_checks_the_states_and_prints_the_ratio_last():
    out = subprocess.run([sys.executable, str(paths.REPO_ROOT / "benchmarks" / "bench_planning_model.py"),
                          "--replans", "2", "--preset", "fast", "--threads", "1"],
                         capture_output=True, text=True, timeout=120, check=True)
    lines = out.stdout.strip().splitlines()
    assert "states identical bit for bit" in lines[0], lines
    full, lean = (int(re.search(rf"{w} model: (\d+) geoms", out.stdout).group(1)) for w in ("full", "lean"))
    assert lean < full
    assert re.fullmatch(r"ratio lean/full: \d+\.\d\d", lines[-1]), lines[-1]


def test_bench_branching_checks_the_trajectories_and_prints_the_ratio_last():
    out = subprocess.run([sys.executable, str(paths.REPO_ROOT / "benchmarks" / "bench_branching.py"),
                          "--planner", "fast", "--forces", "100", "--directions", "+x,-y", "--earliest", "0.1",
                          "--after-push", "0.05"], capture_output=True, text=True, timeout=180, check=True)
    lines = out.stdout.strip().splitlines()
    assert "2 push trials" in lines[0] and "equals its trial run alone" in lines[0], lines
    assert re.fullmatch(r"ratio branched/alone wall time: \d+\.\d\d", lines[-1]), lines[-1]


def test_bench_rollout_blas_times_both_settings_and_prints_the_ratio_last():
    out = subprocess.run([sys.executable, str(paths.REPO_ROOT / "benchmarks" / "bench_rollout_blas.py"),
                          "--steps", "4", "--repeats", "1"], capture_output=True, text=True, timeout=120, check=True)
    lines = out.stdout.strip().splitlines()
    assert re.fullmatch(r"ratio one thread/own threads: \d+\.\d\d", lines[-1]), lines[-1]
    assert sum(line.startswith(("one BLAS thread:", "BLAS's own threads:")) for line in lines) == 2
