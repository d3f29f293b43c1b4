"""`vlbc view`: a traced run becomes one self-contained HTML replay, driven in headless Chromium.

The browser tests need Debian's ``chromium`` and ``chromium-driver`` and the
``selenium`` package (the test extra). They are skipped only where Chromium is
absent and ``CI`` is unset; in CI a missing browser fails them. Refresh the
committed screenshot with::

    VLBC_SCREENSHOT=docs/images/viewer.png python -m pytest -q tests/test_viewer.py
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from vlbc.compiler.trace_format import Trace, read_trace
from vlbc.compiler.tree_ir import TreeIR, save_tree
from vlbc.runtime.cli import main
from vlbc.runtime.debug.viewer import display_nodes, render_html

CHROME_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)
Replay = tuple[Trace, Path]
Capture = pytest.CaptureFixture[str]
VIEWPORT = {"width": 1600, "height": 980, "deviceScaleFactor": 1, "mobile": False}


@pytest.fixture(scope="module")
def replay(pouring_tree: TreeIR, tmp_path_factory: pytest.TempPathFactory) -> tuple[Trace, Path]:
    """`vlbc run --trace --video` of a pouring episode with an interference and a repair, then `vlbc view`."""
    tmp = tmp_path_factory.mktemp("viewer")
    tree = tmp / "pouring.tree.json"
    save_tree(pouring_tree, tree)
    trace_path, page = tmp / "run.jsonl", tmp / "run.html"
    video = tmp / "run.mp4"
    argv = ["run", str(tree), "--seed", "103", "--interference", "1", "--trace", str(trace_path)]
    assert main([*argv, "--video", str(video)]) == 0
    assert video.stat().st_size > 10_000  # --trace and --video together
    assert main(["view", str(trace_path), "-o", str(page)]) == 0
    return read_trace(trace_path), page


def _browser_binaries() -> tuple[str, str] | None:
    browser = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


@pytest.fixture(scope="module")
def driver() -> Iterator[Any]:
    """A headless Chromium under selenium (skipped off CI when there is none)."""
    binaries = _browser_binaries()
    if binaries is None or shutil.which("chromedriver") is None:
        if os.environ.get("CI"):
            pytest.fail(
                "CI is set but chromium / chromedriver are missing (apt-get install chromium chromium-driver)"
            )
        pytest.skip("no chromium + chromedriver here (apt-get install chromium chromium-driver)")
    if os.environ.get("CI"):
        import selenium  # noqa: F401 (fail loudly in CI)
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = binaries[0]
    profile = tempfile.mkdtemp(prefix="vlbc-chromium-")
    for flag in (*CHROME_FLAGS, f"--user-data-dir={profile}"):
        options.add_argument(flag)
    browser = webdriver.Chrome(options=options, service=Service(binaries[1]))
    browser.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", VIEWPORT)
    try:
        yield browser
    finally:
        browser.quit()
        shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="module")
def page(driver: Any, replay: Replay) -> Any:
    """The replay page, loaded and initialised."""
    from selenium.webdriver.support.ui import WebDriverWait

    driver.get(replay[1].resolve().as_uri())
    WebDriverWait(driver, 20).until(lambda d: d.execute_script("return document.body.dataset.ready") == "1")
    return driver


def test_view_writes_one_self_contained_page(replay: Replay) -> None:
    trace, page = replay
    text = page.read_text()
    assert text.startswith("<!DOCTYPE html>")
    assert not re.search(r"https?://|<link\b|src=\"(?!data:)", text)
    assert text.count("data:image/jpeg;base64,") == len(trace.frames)
    assert page.stat().st_size < 12e6


def test_display_nodes_put_the_plan_holder_between_a_reobserve_and_its_skill(
    replay: Replay,
) -> None:
    trace, _ = replay
    nodes = {n["id"]: n for n in display_nodes(trace.header.tree["root"], {})}
    reobserve = next(n for n in nodes.values() if n["kind"] == "reobserve")
    holder = nodes[reobserve["children"][0]]
    assert holder["id"] == reobserve["id"] + ".plan"
    assert holder["children"] == [reobserve["id"] + ".0"]
    assert nodes[reobserve["id"] + ".0"]["parent"] == holder["id"]


def test_a_trace_without_a_tree_lists_its_runtime_nodes_under_their_dotted_parents() -> None:
    nodes = display_nodes(None, {"0": "replay", "0.1": "b", "0.0": "a"})
    assert [n["id"] for n in nodes] == ["0", "0.0", "0.1"]
    assert nodes[0]["children"] == ["0.0", "0.1"]


def test_view_of_a_bad_trace_exits_2_with_the_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"type": "status"}\n')
    assert main(["view", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {bad}:1: bad trace file")
    assert not (tmp_path / "bad.html").exists()


def test_render_html_escapes_script_endings_in_the_data(replay: Replay) -> None:
    text = render_html(replay[0])
    payload = text.split('<script id="trace-data" type="application/json">', 1)[1].split("</script>", 1)[0]
    assert "</" not in payload


def _row(page: Any, node_id: str) -> Any:
    from selenium.webdriver.common.by import By

    return page.find_element(By.CSS_SELECTOR, f'.node[data-node-id="{node_id}"]')


def test_clicking_a_node_shows_its_name_status_history_and_time(page: Any, replay: Replay) -> None:
    from selenium.webdriver.common.by import By

    trace, _ = replay
    repair = trace.repairs[0]
    row = _row(page, repair.node)
    row.click()
    assert "selected" in row.get_attribute("class")
    name = page.find_element(By.ID, "details-name").text
    assert name == next(r.name for r in trace.statuses if r.node == repair.node)
    assert page.find_element(By.ID, "details-status").text in ("INVALID", "RUNNING", "SUCCESS", "FAILURE")
    history = page.find_elements(By.CSS_SELECTOR, "#details-history tr")
    assert len(history) == sum(1 for r in trace.statuses if r.node == repair.node)
    assert "ms wall over" in page.find_element(By.ID, "details-time").text
    assert "repaired" in page.find_element(By.ID, "details-body").text


def test_scrubbing_moves_the_frame_time_and_recolours_the_nodes(page: Any, replay: Replay) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    trace, _ = replay
    last_skill = str(len(trace.header.tree["root"]["children"]) - 1)  # "pour", the last skill
    body = page.find_element(By.TAG_NAME, "body")
    body.send_keys(Keys.HOME)
    assert page.find_element(By.ID, "time-label").text.startswith("t = 0.00 s")
    frame_at_start = page.find_element(By.ID, "frame-time").text
    assert frame_at_start.startswith("frame 1/")
    dot = _row(page, f"0.{last_skill}").find_element(By.CSS_SELECTOR, ".dot")
    colour_at_start = dot.value_of_css_property("background-color")
    assert _row(page, f"0.{last_skill}").get_attribute("data-status") == "INVALID"

    scrubber = page.find_element(By.ID, "scrubber")
    near_end = scrubber.size["width"] // 2 - 3  # offsets count from the centre: this is the right end
    ActionChains(page).move_to_element_with_offset(scrubber, near_end, 0).click().perform()
    assert page.find_element(By.ID, "time-label").text.split(" s")[0] == "t = " + page.execute_script(
        "return window.vlbcViewer.time.toFixed(2)"
    )
    assert _row(page, f"0.{last_skill}").get_attribute("data-status") == "SUCCESS"
    assert dot.value_of_css_property("background-color") != colour_at_start
    assert page.find_element(By.ID, "frame-time").text != frame_at_start

    body.send_keys(Keys.ARROW_LEFT)  # back onto the shown frame's time
    frame_label = page.find_element(By.ID, "frame-time").text
    assert frame_label.endswith("@ " + page.find_element(By.ID, "time-label").text.split()[2] + " s")
    index = int(frame_label.split()[1].split("/")[0])
    body.send_keys(Keys.ARROW_LEFT)  # one frame back
    assert page.find_element(By.ID, "frame-time").text.startswith(f"frame {index - 1}/")


def test_the_replay_renders_without_errors_and_makes_a_screenshot(
    page: Any, replay: Replay, tmp_path: Path
) -> None:
    trace, _ = replay
    repair = trace.repairs[0]
    _row(page, repair.node).click()
    page.execute_script(f"window.vlbcViewer.setTime({repair.t_s + 0.1})")
    errors = [e for e in page.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == []
    shot = tmp_path / "viewer.png"
    assert page.save_screenshot(str(shot))
    assert shot.stat().st_size > 50_000
    target = os.environ.get("VLBC_SCREENSHOT")
    if target:
        Path(target).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(shot, target)
