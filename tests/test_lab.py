"""`make lab`: JupyterLab serves the py:percent notebooks as notebooks and runs them in the go1study kernel.

One server, started headless on a free localhost port with a token and the repository's
.jupyter config (as `make lab` starts it), answers the REST API, runs a fast-mode notebook
through its own kernel over the websocket channels, and shows a notebook in Chromium.
"""

from __future__ import annotations

import asyncio
import json
import os
import re
import secrets
import socket
import subprocess
import sys
import time
import urllib.request
import uuid
from pathlib import Path

import pytest

from go1study import paths

pytest.importorskip("jupyterlab", reason="JupyterLab is missing: pip install -e '.[lab]' (make venv does)")

KERNEL = "go1study"
NOTEBOOKS = sorted(p.name for p in paths.NOTEBOOK_DIR.glob("[0-9][0-9]_*.py"))
#: The notebook run through the server: cheap in fast mode.
RUN_NOTEBOOK = "00_model_loading.py"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Lab:
    def __init__(self, port: int, token: str):
        self.port, self.token = port, token
        self.url = f"http://127.0.0.1:{port}"

    def api(self, path: str, method: str = "GET", body: dict | None = None):
        req = urllib.request.Request(f"{self.url}{path}", method=method,
                                     data=None if body is None else json.dumps(body).encode(),
                                     headers={"Authorization": f"token {self.token}",
                                              "Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=60) as resp:
            text = resp.read().decode()
        return json.loads(text) if text else None


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    kernels = subprocess.run([sys.executable, "-m", "jupyter", "kernelspec", "list", "--json"],
                             capture_output=True, text=True, check=True).stdout
    spec = json.loads(kernels)["kernelspecs"].get(KERNEL)
    assert spec, f"no {KERNEL!r} kernel: `make venv` installs it (python -m ipykernel install --sys-prefix)"
    assert Path(spec["resource_dir"]).is_relative_to(Path(sys.prefix)), "the kernel belongs in the venv's prefix"
    port, token = _free_port(), secrets.token_hex(16)
    log = tmp_path_factory.mktemp("lab") / "server.log"
    env = dict(os.environ, JUPYTER_CONFIG_DIR=str(paths.REPO_ROOT / ".jupyter"), GO1STUDY_FAST="1")
    # As `make lab` starts it, plus a fixed port, a token and no browser.
    with open(log, "w") as out:
        proc = subprocess.Popen([str(Path(sys.executable).parent / "jupyter-lab"), "--no-browser",
                                 f"--port={port}", "--ServerApp.port_retries=0",
                                 f"--IdentityProvider.token={token}"],
                                stdout=out, stderr=subprocess.STDOUT, env=env, cwd=paths.REPO_ROOT)
    server = Lab(port, token)
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                server.api("/api/status")
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise AssertionError(f"JupyterLab did not start:\n{log.read_text()[-3000:]}") from None
                time.sleep(0.5)
        yield server
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    assert proc.returncode is not None


def test_every_numbered_notebook_is_listed_as_a_notebook(lab):
    listing = lab.api("/api/contents")
    types = {item["name"]: item["type"] for item in listing["content"]}
    assert NOTEBOOKS, "no numbered notebooks"
    for name in NOTEBOOKS:
        assert types.get(name) == "notebook", f"{name} is served as {types.get(name)!r}, not as a notebook"
    assert not [n for n in types if re.fullmatch(r"\d\d_.*\.ipynb", n)], "the built .ipynb copies should be hidden"
    model = lab.api(f"/api/contents/{RUN_NOTEBOOK}?content=1")
    assert model["type"] == "notebook" and model["format"] == "json"
    assert model["content"]["cells"][0]["cell_type"] == "markdown"


def test_the_built_notebooks_name_the_projects_kernel(tmp_path):
    """Each .ipynb is built by the Makefile's rule; its metadata names the go1study kernel."""
    makefile = (paths.REPO_ROOT / "Makefile").read_text()
    rule = re.search(r"^notebooks/%\.ipynb: .*\n\t(.+)$", makefile, flags=re.M)
    assert rule, "no notebooks/%.ipynb rule in the Makefile"
    command = rule.group(1).replace("$(VENV)/bin/", str(Path(sys.executable).parent) + "/")
    import jupytext

    # Build the first notebook and each whose own header names another kernel (a build takes seconds).
    headers = {name: jupytext.read(paths.NOTEBOOK_DIR / name).metadata.get("kernelspec", {}).get("name")
               for name in NOTEBOOKS}
    for name in [NOTEBOOKS[0]] + [n for n in NOTEBOOKS[1:] if headers[n] != KERNEL]:
        out = tmp_path / name.replace(".py", ".ipynb")
        line = command.replace("$@", str(out)).replace("$<", str(paths.NOTEBOOK_DIR / name))
        subprocess.run(line, shell=True, check=True, cwd=paths.REPO_ROOT)
        kernelspec = json.loads(out.read_text())["metadata"]["kernelspec"]
        assert kernelspec["name"] == KERNEL, f"{name}: built with kernelspec {kernelspec}"


def test_make_lab_starts_jupyterlab_with_the_repositorys_config():
    makefile = (paths.REPO_ROOT / "Makefile").read_text()
    recipe = re.search(r"^lab: .*\n((?:\t.*\n)+)", makefile, flags=re.M)
    assert recipe and "JUPYTER_CONFIG_DIR=$(CURDIR)/.jupyter" in recipe.group(1) and "jupyter lab" in recipe.group(1)
    venv = makefile[makefile.index("$(STAMP):"):]
    assert re.search(r"pip install -e '\.\[[a-z,]*\blab\b[a-z,]*\]'", venv), "make venv must install the lab extra"
    assert "ipykernel install --sys-prefix --name go1study" in venv
    assert (paths.REPO_ROOT / ".jupyter" / "jupyter_server_config.py").is_file()


def test_a_notebook_saved_in_the_lab_is_written_back_as_py_percent(lab):
    source = lab.api(f"/api/contents/{RUN_NOTEBOOK}?content=1")["content"]
    source["cells"] = source["cells"][:2] + [{"cell_type": "code", "source": "PUSH_FORCE_N = 123.0", "metadata": {},
                                              "outputs": [], "execution_count": None}]
    name = f"lab_save_check_{uuid.uuid4().hex[:8]}.py"
    path = paths.NOTEBOOK_DIR / name
    try:
        saved = lab.api(f"/api/contents/{name}", "PUT", {"type": "notebook", "format": "json", "content": source})
        assert saved["type"] == "notebook"
        text = path.read_text()
        assert "# %%\nPUSH_FORCE_N = 123.0" in text and "format_name: percent" in text
        assert not path.with_suffix(".ipynb").exists(), "saving must not pair a .ipynb with the source"
    finally:
        path.unlink(missing_ok=True)


def test_the_only_kernel_offered_is_the_projects(lab):
    specs = lab.api("/api/kernelspecs")
    assert specs["default"] == KERNEL and set(specs["kernelspecs"]) == {KERNEL}
    argv = specs["kernelspecs"][KERNEL]["spec"]["argv"]
    assert Path(argv[0]).resolve() == Path(sys.executable).resolve()


async def _execute(lab: Lab, kernel_id: str, sources: list[str], timeout_s: float) -> list[list[dict]]:
    """Run each source in the kernel over the websocket channels; returns each one's iopub outputs."""
    from tornado.websocket import websocket_connect

    ws = await websocket_connect(f"ws://127.0.0.1:{lab.port}/api/kernels/{kernel_id}/channels?token={lab.token}")
    session, results = uuid.uuid4().hex, []
    try:
        for source in sources:
            msg_id = uuid.uuid4().hex
            await ws.write_message(json.dumps({
                "header": {"msg_id": msg_id, "msg_type": "execute_request", "username": "test", "session": session,
                           "version": "5.3", "date": ""},
                "parent_header": {}, "metadata": {}, "channel": "shell", "buffers": [],
                "content": {"code": source, "silent": False, "store_history": True, "user_expressions": {},
                            "allow_stdin": False, "stop_on_error": True}}))
            outputs, idle, replied = [], False, None
            while not (idle and replied):
                raw = await asyncio.wait_for(ws.read_message(), timeout=timeout_s)
                assert raw is not None, "the kernel's websocket closed"
                msg = json.loads(raw)
                if msg.get("parent_header", {}).get("msg_id") != msg_id:
                    continue
                kind = msg["header"]["msg_type"]
                if kind == "execute_reply":
                    replied = msg["content"]["status"]
                elif kind == "status" and msg["content"]["execution_state"] == "idle":
                    idle = True
                elif kind in ("stream", "execute_result", "display_data", "error"):
                    outputs.append({"type": kind, **msg["content"]})
            results.append(outputs)
            errors = [o for o in outputs if o["type"] == "error"]
            assert replied == "ok" and not errors, f"cell failed:\n{source[:300]}\n{errors}"
    finally:
        ws.close()
    return results


def _text(outputs: list[dict]) -> str:
    parts = []
    for o in outputs:
        parts.append(o.get("text", "") if o["type"] == "stream" else o.get("data", {}).get("text/plain", ""))
    return "".join(parts)


def test_a_fast_notebook_runs_in_the_servers_kernel_and_its_outputs_come_back(lab):
    notebook = lab.api(f"/api/contents/{RUN_NOTEBOOK}?content=1")["content"]
    sources = [c["source"] for c in notebook["cells"] if c["cell_type"] == "code"]
    # A session for the notebook, as the lab opens one: its kernel starts in notebooks/.
    session = lab.api("/api/sessions", "POST", {"path": RUN_NOTEBOOK, "type": "notebook", "name": RUN_NOTEBOOK,
                                                "kernel": {"name": KERNEL}})
    kernel_id = session["kernel"]["id"]
    try:
        probe = "import os, sys; print(sys.executable); print(os.getcwd()); print(os.environ.get('GO1STUDY_FAST'))"
        results = asyncio.run(_execute(lab, kernel_id, [probe, *sources], timeout_s=300))
    finally:
        lab.api(f"/api/sessions/{session['id']}", "DELETE")
    executable, cwd, fast = _text(results[0]).split()
    assert Path(executable).resolve() == Path(sys.executable).resolve()
    assert Path(cwd).resolve() == paths.NOTEBOOK_DIR.resolve() and fast == "1"
    printed = _text([o for cell in results[1:] for o in cell])
    mass = re.search(r"total mass of the model: (\d+\.\d+) kg", printed)
    assert mass and abs(float(mass.group(1)) - 12.74) < 0.05, printed[-2000:]
    assert "bodies" in printed and "joints" in printed
    # Figures and the video come back as rich outputs.
    assert any(o["type"] == "display_data" for cell in results for o in cell)


@pytest.mark.skipif(not CHROMIUM.exists(), reason="no /usr/bin/chromium for the browser test: apt-get install chromium")
def test_a_notebook_opens_in_jupyterlab_in_chromium(lab, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api", reason="pip install -e '.[book]' (Playwright)")
    name = "01_environment.py"
    cells = [c for c in lab.api(f"/api/contents/{name}?content=1")["content"]["cells"]]
    heading = next(c["source"] for c in cells if c["cell_type"] == "markdown").splitlines()[0].lstrip("# ").strip()
    with sync_api.sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(
            str(tmp_path / "chromium-profile"), executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS,
            viewport={"width": 1280, "height": 900})
        try:
            page = context.new_page()
            # A double click in the file browser opens the .py as a notebook (lab/settings/overrides.json).
            page.goto(f"{lab.url}/lab?token={lab.token}", wait_until="domcontentloaded", timeout=120_000)
            item = page.locator(".jp-DirListing-item", has_text=name)
            item.wait_for(timeout=120_000)
            item.dblclick()
            page.locator(".jp-NotebookPanel .jp-Cell").first.wait_for(timeout=120_000)
            page.wait_for_function(f"document.querySelectorAll('.jp-NotebookPanel .jp-Cell').length >= {len(cells)}",
                                   timeout=60_000)
            shown = page.locator(".jp-NotebookPanel .jp-Cell").count()
            title = page.locator(".jp-NotebookPanel .jp-MarkdownOutput h1").first.inner_text(timeout=60_000)
            # The toolbar says "No Kernel" until the session has picked one: wait for the pick, then read it.
            page.wait_for_function("(() => { const e = document.querySelector("
                                   "'.jp-NotebookPanel .jp-Toolbar-kernelName');"
                                   " return e && e.innerText.trim() && e.innerText.trim() !== 'No Kernel'; })()",
                                   timeout=60_000)
            kernel = page.locator(".jp-NotebookPanel .jp-Toolbar-kernelName").first.inner_text(timeout=60_000)
            page.screenshot(path=str(tmp_path / "lab.png"))
        finally:
            context.close()
    assert shown == len(cells)
    assert heading in title.replace("¶", "").strip()
    assert "go1study" in kernel
