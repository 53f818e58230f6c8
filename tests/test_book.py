"""The reader's edition: the README's generated results section, the site's pages, and the site in Chromium."""

from __future__ import annotations

import base64
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from go1study import book, paths

nbformat = pytest.importorskip("nbformat")
pytest.importorskip("nbconvert", reason="the book needs nbconvert: pip install -e '.[book]'")

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _claims() -> pd.DataFrame:
    return pd.read_csv(paths.RESULTS_DIR / "claims.csv")


# ---------------------------------------------------------------- README and figure


def test_readme_results_section_is_what_the_claims_table_renders_now():
    readme = (paths.REPO_ROOT / "README.md").read_text()
    assert book.replace_section(readme, book.results_section(_claims())) == readme, \
        "README's results section is stale: run `python -m go1study.book readme`"


def test_results_section_shows_every_claim_and_the_readers_columns():
    claims = _claims()
    section = book.results_section(claims)
    assert section.startswith(book.README_START) and section.endswith(book.README_END)
    table = [line for line in section.splitlines() if line.startswith("|")]
    assert len(table) == len(claims) + 2
    assert table[0] == "| " + " | ".join(book.glance_columns(claims)) + " |"
    assert "ours RL mean" not in table[0] and "verdict" in table[0]


def test_results_section_names_the_policies_its_tables_ran_and_says_when_they_are_not_the_studys(tmp_path):
    import json

    from go1study import rl

    def record(name, dirs):
        (tmp_path / f"{name}.meta.json").write_text(json.dumps(
            {"controllers": [{"policy_dir": d} for d in dirs] + [{"planner": {}}]}))

    record("push_x", ["/x/data/policies/ppo_tuned", "/x/data/policies/ppo_tuned_s1"])
    record("rl_policies", ["/x/data/policies/ppo_wide"])  # every recipe: not the experiments' RL
    (tmp_path / "broken.meta.json").write_text("{")
    assert book.policies_of(tmp_path) == ["ppo_tuned", "ppo_tuned_s1"]
    section = book.results_section(pd.DataFrame({"claim": ["1"], "verdict": ["agrees"]}), results_dir=tmp_path)
    flat = " ".join(section.split())
    assert "RL rows are the policies `ppo_tuned`, `ppo_tuned_s1`." in flat
    assert f"recipe is now `rl.{rl.STUDY_RECIPE}()`" in flat
    record("push_x", [f"/x/ppo_{rl.STUDY_RECIPE}", f"/x/ppo_{rl.STUDY_RECIPE}_s1", f"/x/ppo_{rl.STUDY_RECIPE}_s2"])
    flat = " ".join(book.results_section(pd.DataFrame({"claim": ["1"]}), results_dir=tmp_path).split())
    assert "RL rows are the policies" in flat and "recipe is now" not in flat


def test_results_section_renders_whatever_columns_a_new_table_has():
    claims = pd.DataFrame({"claim": ["1", "2"], "finding": ["a | b", None], "n seeds": [10, 10]})
    table = [line for line in book.results_section(claims).splitlines() if line.startswith("|")]
    assert table[0] == "| claim | finding | n seeds |"  # too few known columns: all of them
    assert table[2] == "| 1 | a \\| b | 10 |" and table[3] == "| 2 |  | 10 |"
    assert book.verdict_summary(claims) == ""
    assert book.verdict_summary(pd.DataFrame({"verdict": ["agrees", "agrees (noise)", "disagrees"]})) == \
        "Verdicts over 3 claims: agrees 2, disagrees 1."


def test_results_section_picks_the_readers_columns_of_a_snake_case_table():
    claims = pd.DataFrame({"claim": ["1"], "metric": ["vy variance"], "ours_rl": ["0.1 [0.09, 0.11]"],
                           "ours_mpc": ["0.2 [0.1, 0.3]"], "diff_ci_low": [0.05], "p_holm": [0.012345],
                           "verdict": ["inconclusive"], "why": ["too few trials"]})
    table = [line for line in book.results_section(claims).splitlines() if line.startswith("|")]
    assert table[0] == "| claim | metric | ours_rl | ours_mpc | p_holm | verdict |"
    assert table[2] == "| 1 | vy variance | 0.1 [0.09, 0.11] | 0.2 [0.1, 0.3] | 0.0123 | inconclusive |"
    assert book.glance_columns(claims, extra=("why",))[-1] == "why"


def test_replace_section_needs_the_markers():
    with pytest.raises(ValueError, match="results-at-a-glance"):
        book.replace_section("# a README without the section\n", "x")
    text = f"top\n{book.README_START}\nold\n{book.README_END}\nbottom\n"
    assert book.replace_section(text, "NEW") == "top\nNEW\nbottom\n"


def test_headline_figure_is_committed_small_and_drawn_from_the_max_push_table():
    assert book.HEADLINE_FIGURE.is_file(), "run `python -m go1study.book readme`"
    assert book.HEADLINE_FIGURE.stat().st_size < 150_000
    fig = book.headline_figure(pd.read_csv(paths.RESULTS_DIR / "max_push.csv"))
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["+x", "−x", "+y", "−y"]
    assert "(N)" in ax.get_ylabel() and ax.get_title()
    with pytest.raises(ValueError, match="max_force_n"):
        book.headline_figure(pd.DataFrame({"controller": ["RL"], "direction": ["+x"]}))


# ---------------------------------------------------------------- pages


def _frames(n: int = 12, size: tuple[int, int] = (48, 64)) -> list[np.ndarray]:
    return [np.full((*size, 3), 20 * i % 255, dtype=np.uint8) for i in range(n)]


def _figure_png() -> str:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(2, 1.5), layout="constrained")
    fig.subplots().plot([0, 1], [0, 1])
    return base64.b64encode(book.figure_png(fig)).decode()


def _executed_notebook():
    """A notebook with the outputs the study's notebooks make: a figure, a video, a folded solution."""
    import mediapy

    from go1study import render  # noqa: F401  (gives mediapy its ffmpeg)

    v4 = nbformat.v4
    video = mediapy.show_video(_frames(), fps=10, return_html=True)
    cells = [
        v4.new_markdown_cell("# 99 · A test notebook\n\nIt has a figure, a video and an exercise."),
        v4.new_code_cell("plot()", outputs=[v4.new_output("display_data", data={"image/png": _figure_png(),
                                                                               "text/plain": "<Figure>"})]),
        v4.new_code_cell("media.show_video(frames)", outputs=[v4.new_output(
            "display_data", data={"text/html": video, "text/plain": "<IPython.core.display.HTML object>"})]),
        v4.new_markdown_cell("## Try it\n\n1. Double the push."),
        v4.new_markdown_cell("The robot falls: SOLUTION-TEXT.", metadata={"tags": ["solution"]}),
        v4.new_code_cell("print('SOLUTION-CODE')", metadata={"tags": ["solution"]}),
        v4.new_markdown_cell("## AFTER-THE-SOLUTION"),
    ]
    return v4.new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                                 "language": "python"}})


def test_a_page_folds_solution_cells_and_loads_nothing_from_the_network():
    page = book.notebook_page(_executed_notebook(), nav_html='<nav class="book-nav">NAV</nav>')
    start = page.index('<details class="book-solution">')
    end = page.index("</details>", start)
    assert start < page.index("SOLUTION-TEXT") < page.index("SOLUTION-CODE") < end < page.index("AFTER-THE-SOLUTION")
    assert page.index("Try it") < start
    assert page.count("<details") == 1 and page.count("NAV") == 2  # one section for consecutive solution cells
    assert "<video" in page and "data:video/mp4;base64," in page and "data:image/png;base64," in page
    assert "require.js" not in page and "mathjax" not in page.lower()
    assert 'src="http' not in page and "import(\"http" not in page.split("jp-Mermaid")[0]


def test_a_page_with_a_formula_loads_mathjax():
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("$$\\mathrm{CoT} = \\frac{E}{mgd}$$")])
    assert book.has_math(nb) and "mathjax" in book.notebook_page(nb).lower()
    assert not book.has_math(nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("costs 5 $ or 6")]))


def test_build_book_needs_executed_notebooks(tmp_path):
    with pytest.raises(ValueError, match="make study"):
        book.build_book(book.BookConfig(notebooks_dir=tmp_path, out_dir=tmp_path / "site"))
    with pytest.raises(ValueError, match="fast"):
        book.BookConfig(fast="yes")


def test_the_command_line_says_what_to_run(tmp_path, capsys):
    assert book.main(["build", "--notebooks", str(tmp_path), "--out", str(tmp_path / "site"),
                      "--results", str(tmp_path)]) == 2
    assert "make study" in capsys.readouterr().err
    assert book.main(["readme", "--check"]) == 0 and "up to date" in capsys.readouterr().out


def test_build_book_writes_an_index_that_links_every_page(tmp_path):
    nb_dir = tmp_path / "notebooks"
    nb_dir.mkdir()
    for name in ("00_first", "01_second"):
        nbformat.write(_executed_notebook(), nb_dir / f"{name}.ipynb")
    written = book.build_book(book.BookConfig(notebooks_dir=nb_dir, out_dir=tmp_path / "site", fast=True))
    assert [p.name for p in written] == ["index.html", "00_first.html", "01_second.html"]
    index = written[0].read_text()
    assert 'href="00_first.html"' in index and 'href="01_second.html"' in index and "fast-mode" in index
    assert "<table" in index and 'src="headline.png"' in index and (tmp_path / "site" / "headline.png").is_file()
    assert 'href="01_second.html"' in written[1].read_text() and 'href="00_first.html"' in written[2].read_text()


def test_build_book_degrades_on_missing_or_unknown_results_tables(tmp_path):
    nb_dir, results = tmp_path / "notebooks", tmp_path / "results"
    nb_dir.mkdir()
    results.mkdir()
    nbformat.write(_executed_notebook(), nb_dir / "00_first.ipynb")
    index = book.build_book(book.BookConfig(notebooks_dir=nb_dir, out_dir=tmp_path / "a", results_dir=results))[0]
    assert "no claims table" in index.read_text() and "no max-push table" in index.read_text()
    pd.DataFrame({"controller": ["RL"], "force": [1.0]}).to_csv(results / "max_push.csv", index=False)
    index = book.build_book(book.BookConfig(notebooks_dir=nb_dir, out_dir=tmp_path / "b", results_dir=results))[0]
    assert "no headline figure" in index.read_text() and "max_force_n" in index.read_text()


# ---------------------------------------------------------------- the site in a real browser


def _execute_fast(source: Path, out: Path) -> None:
    import jupytext
    from nbclient import NotebookClient

    nb = jupytext.read(source)
    with pytest.MonkeyPatch.context() as env:  # the kernel inherits this process's environment
        env.setenv("GO1STUDY_FAST", "1")
        env.setenv("GO1STUDY_OUTPUT", str(out.parent / "outputs"))
        NotebookClient(nb, timeout=120, kernel_name="python3",
                       resources={"metadata": {"path": str(source.parent)}}).execute()
    nbformat.write(nb, out)


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """A site built from notebook 00 executed in fast mode and the test notebook above."""
    root = tmp_path_factory.mktemp("book")
    nb_dir = root / "notebooks"
    nb_dir.mkdir()
    first = sorted(paths.NOTEBOOK_DIR.glob("00_*.py"))[0]
    _execute_fast(first, nb_dir / f"{first.stem}.ipynb")
    nbformat.write(_executed_notebook(), nb_dir / "99_test.ipynb")
    book.build_book(book.BookConfig(notebooks_dir=nb_dir, out_dir=root / "site", fast=True))
    return root / "site"


_CHECK_MEDIA = """async () => {
  const sleep = ms => new Promise(r => setTimeout(r, ms));
  const imgs = Array.from(document.images);
  for (let i = 0; i < 50 && !imgs.every(im => im.complete); i++) await sleep(100);
  const videos = [];
  for (const v of document.querySelectorAll('video')) {
    v.loop = false; v.muted = true; v.pause();
    for (let i = 0; i < 100 && v.readyState < 2 && !v.error; i++) await sleep(100);
    const ready = v.readyState;
    v.currentTime = 0;
    await Promise.race([v.play().catch(e => null), sleep(3000)]);  // never settles without a source
    for (let i = 0; i < 50 && v.currentTime === 0 && !v.error; i++) await sleep(100);
    videos.push({ready, time: v.currentTime, error: v.error && v.error.code,
                 frames: v.getVideoPlaybackQuality().totalVideoFrames});
  }
  return {images: imgs.map(im => ({src: im.src.slice(0, 40), width: im.naturalWidth})), videos};
}"""


@pytest.mark.skipif(not CHROMIUM.exists(), reason="no /usr/bin/chromium for the browser test: apt-get install chromium")
def test_every_page_loads_in_chromium_with_figures_drawn_and_videos_playing(site, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api", reason="pip install -e '.[book]' (Playwright)")
    pages = sorted(site.glob("*.html"))
    assert [p.name for p in pages][-1] == "index.html" and len(pages) == 3
    seen_videos = 0
    with sync_api.sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(
            str(tmp_path / "chromium-profile"), executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
        try:
            for path in pages:
                page = context.new_page()
                errors = []
                page.on("console", lambda msg: errors.append(msg.text) if msg.type == "error" else None)
                page.on("pageerror", lambda exc: errors.append(str(exc)))
                page.on("requestfailed", lambda req: errors.append(f"request failed: {req.url[:80]}"))
                page.goto(path.as_uri(), wait_until="load")
                media = page.evaluate(_CHECK_MEDIA)
                page.close()
                assert not errors, f"{path.name}: {errors}"
                assert media["images"], f"{path.name} shows no image"
                assert all(im["width"] > 0 for im in media["images"]), f"{path.name}: {media['images']}"
                for video in media["videos"]:
                    assert video["error"] is None and video["ready"] >= 2, f"{path.name}: {video}"
                    assert video["time"] > 0 and video["frames"] > 0, f"{path.name}: the video does not play: {video}"
                seen_videos += len(media["videos"])
        finally:
            context.close()
    assert seen_videos >= 2
    shutil.rmtree(tmp_path / "chromium-profile", ignore_errors=True)


def test_a_notebook_that_ends_with_a_solution_cell_folds_it():
    # The template looks one cell ahead; after the last cell there is none (a jinja Undefined).
    import jinja2

    from go1study import book

    assert book.is_solution(jinja2.Undefined()) is False
    assert book.is_solution(None) is False
    assert book.is_solution(nbformat.v4.new_code_cell("x", metadata={"tags": ["solution"]})) is True


def test_results_section_names_the_planner_its_tables_ran_and_says_when_it_is_not_the_studys(tmp_path):
    import json

    from go1study import planner
    from go1study.io import config_to_dict

    def record(cfg):
        (tmp_path / "push_x.meta.json").write_text(json.dumps(
            {"controllers": [{"kind": "mpc", "planner": config_to_dict(cfg)}, {"kind": "ppo", "planner": None}]},
            default=str))

    record(planner.tuned())
    flat = " ".join(book.results_section(pd.DataFrame({"claim": ["1"]}), results_dir=tmp_path).split())
    assert "Its MPC rows are `planner.tuned()`." in flat and "The study's MPC is now `planner.study()`" in flat
    record(planner.study())
    flat = " ".join(book.results_section(pd.DataFrame({"claim": ["1"]}), results_dir=tmp_path).split())
    assert "Its MPC rows are `planner.study()`." in flat and "MPC is now" not in flat
    # Tables that ran different planners: each planner is named with its tables.
    (tmp_path / "terrain.meta.json").write_text(json.dumps(
        {"controllers": [{"kind": "mpc", "planner": config_to_dict(planner.tuned())}]}, default=str))
    flat = " ".join(book.results_section(pd.DataFrame({"claim": ["1"]}), results_dir=tmp_path).split())
    assert "Its MPC rows are `planner.study()` (push_x), `planner.tuned()` (terrain)." in flat, flat
    assert "measures it in every table" in flat
