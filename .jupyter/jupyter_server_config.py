"""JupyterLab for the study: `make lab` runs it with JUPYTER_CONFIG_DIR pointing here.

The jupytext server extension (part of the pinned jupytext) serves the py:percent sources in
notebooks/ as notebooks and saves edits back to the .py files; lab/settings/overrides.json makes
a double click open them as notebooks (and keeps the lab off the network: no news, no update
checks, no extension manager). Only the project's kernel, `go1study` (installed into
.venv by `make venv`), is offered, so a notebook never runs in another interpreter.
"""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

c = get_config()  # noqa: F821 (defined by the config loader)
c.ServerApp.root_dir = str(ROOT / "notebooks")
c.ServerApp.ip = "127.0.0.1"  # this machine only
c.ServerApp.allow_root = True  # containers and CI run as root
c.MappingKernelManager.default_kernel_name = "go1study"
c.KernelSpecManager.allowed_kernelspecs = {"go1study"}
# The .ipynb beside each source are built copies for the tests (make notebooks): hide them.
c.ContentsManager.hide_globs = ["__pycache__", "*.pyc", "*.pyo", ".DS_Store", "*~", "[0-9][0-9]_*.ipynb"]
c.LabApp.app_settings_dir = str(ROOT / ".jupyter" / "lab" / "settings")
# What a reader changes in the lab (theme, layout) stays out of the repository.
c.LabApp.user_settings_dir = str(ROOT / "outputs" / "jupyter" / "user-settings")
c.LabApp.workspaces_dir = str(ROOT / "outputs" / "jupyter" / "workspaces")
