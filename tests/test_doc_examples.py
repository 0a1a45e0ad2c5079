"""Every fenced Python and shell block of README.md and docs/*.md runs (docs/development.md,
"Running the documentation's examples", describes the convention).

One test per block, its id the file and line of the block (``docs/cli.md:3``). The blocks of a
page share a fresh temporary working directory and, for Python, one namespace, and run in
order: a test that is selected alone first runs the blocks before it on its page.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from doc_blocks import (CONSOLE, DOC_FILES, PYTHON, ROOT, SHELL, background_nodes,
                        command_lines, console_parts, extract, printed)

BIN = Path(sys.executable).parent
BLOCKS = [block for path in DOC_FILES for block in extract(path)]
#: Seconds a block may take; the examples are meant to be well under 10 s each.
BLOCK_TIMEOUT_S = 60.0
#: Seconds the nodes of a background block have to appear on the ROS graph.
STARTUP_TIMEOUT_S = 30.0


class Page:
    """One Markdown file's run: its directory, its Python namespace, the blocks done so far."""

    def __init__(self, path: Path, directory: Path, domain_id: int):
        self.blocks = [block for block in BLOCKS if block.path == path]
        self.directory = directory
        (directory / "config").symlink_to(ROOT / "config")  # as in a source checkout
        self.namespace = {"__name__": "__doc_example__"}
        self.done = 0
        self.domain_id = domain_id
        self.env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}",
                        MPLBACKEND="Agg", ROS_DOMAIN_ID=str(domain_id),
                        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")

    def run_through(self, block) -> None:
        """Run every block of the page up to and including ``block`` that has not run."""
        index = self.blocks.index(block)
        while self.done <= index:
            current = self.blocks[self.done]
            self.done += 1
            if current is block:
                run_block(self, current)
            else:
                try:
                    run_block(self, current)
                except BaseException as exc:  # reported by that block's own test
                    if isinstance(exc, KeyboardInterrupt):
                        raise


_pages: dict = {}


@pytest.fixture
def page_of(tmp_path_factory):
    def get(block):
        if block.path not in _pages:
            from ros_support import next_domain_id  # noqa: I100  (imports rclpy)
            name = re.sub(r"\W", "_", str(block.path.relative_to(ROOT)))
            _pages[block.path] = Page(block.path, tmp_path_factory.mktemp(name),
                                      next_domain_id())
        return _pages[block.path]
    return get


def run_block(page: Page, block) -> None:
    """Run one block as its language and directive say; fail with the block's place."""
    if block.mode == "write":
        (page.directory / block.argument).write_text(block.text, encoding="utf-8")
    elif block.mode == "covered-by":
        check_covered_by(block)
    elif block.mode == "background":
        run_background(page, block)
    elif block.language in PYTHON:
        run_python(page, block)
    elif block.language in SHELL:
        result = shell(page, block.text, strict=True)
        assert result.returncode == 0, failure(block, result)
    elif block.language in CONSOLE:
        script, expected = console_parts(block.text)
        result = shell(page, script, strict=False)
        assert result.returncode == 0, failure(block, result)
        lines = result.stdout.splitlines()
        missing = [line for line in expected if not printed(line, lines)]
        assert not missing, (f"{block.where}: the output shown is not what the commands print;"
                             f" not printed: {missing}\n" + failure(block, result))


def shell(page: Page, script: str, strict: bool):
    options = ["-e", "-o", "pipefail"] if strict else ["-o", "pipefail"]
    return subprocess.run(["bash", *options, "-c", script], cwd=page.directory, env=page.env,
                          stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=BLOCK_TIMEOUT_S)


def failure(block, result) -> str:
    return (f"{block.where}: exit status {result.returncode}\n--- block:\n{block.text}"
            f"--- output (last 3000 characters):\n{result.stdout[-3000:]}")


def run_python(page: Page, block) -> None:
    # Line numbers in a traceback are the doc's: the code starts on the line after the fence.
    code = compile("\n" * block.line + block.text, str(block.path), "exec")
    previous = os.getcwd()
    saved = {key: os.environ.get(key) for key in ("MPLBACKEND",)}
    os.chdir(page.directory)
    os.environ["MPLBACKEND"] = "Agg"
    try:
        exec(code, page.namespace)
    finally:
        os.chdir(previous)
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def check_covered_by(block) -> None:
    target, _, name = block.argument.partition("::")
    test_file = ROOT / target
    assert test_file.is_file(), f"{block.where}: covered-by {target}: no such test file"
    if name:
        assert re.search(rf"^def {re.escape(name)}\(", test_file.read_text(), re.M), (
            f"{block.where}: covered-by {block.argument}: no test {name} in {target}")


def run_background(page: Page, block) -> None:
    """Start every command of the block, wait until its nodes are on the graph while all the
    processes live, then SIGINT each and expect exit 0."""
    from ros_support import RosHarness  # noqa: I100  (imports rclpy)
    wanted = background_nodes(block.argument)
    processes = [subprocess.Popen(["bash", "-c", f"exec {command}"], cwd=page.directory,
                                  env=page.env, stdin=subprocess.DEVNULL,
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
                 for command in command_lines(block.text)]
    ros = RosHarness(domain_id=page.domain_id)
    try:
        client = ros.client("doc_example_probe")
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        seen: set = set()
        while time.monotonic() < deadline and not set(wanted) <= seen:
            if any(process.poll() is not None for process in processes):
                break
            ros.executor.spin_once(timeout_sec=0.1)  # discovery happens while spinning
            seen = {f"{ns.rstrip('/')}/{name}"
                    for name, ns in client.get_node_names_and_namespaces()}
        dead = [command for command, process in zip(command_lines(block.text), processes)
                if process.poll() is not None]
        assert not dead, f"{block.where}: exited during start-up: {dead}\n" + outputs(processes)
        missing = sorted(set(wanted) - seen)
        assert not missing, (f"{block.where}: not on the ROS graph after {STARTUP_TIMEOUT_S:g} s:"
                             f" {missing} (seen: {sorted(seen)})\n" + outputs(processes))
    finally:
        ros.close()
        for process in processes:
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        codes = []
        for process in processes:
            try:
                codes.append(process.wait(timeout=10))
            except subprocess.TimeoutExpired:
                process.kill()
                codes.append("killed after 10 s")
    assert codes == [0] * len(processes), (f"{block.where}: exit statuses after SIGINT {codes}\n"
                                           + outputs(processes))


def outputs(processes) -> str:
    texts = []
    for process in processes:
        if process.poll() is not None and process.stdout is not None:
            texts.append(process.stdout.read()[-2000:])
    return "\n---\n".join(texts)


#: The pages that start nodes in the background: all their blocks talk DDS (marked ``ros``).
PAGES_WITH_NODES = {block.path for block in BLOCKS if block.mode == "background"}


@pytest.mark.slow
@pytest.mark.parametrize("block", [
    pytest.param(b, marks=[pytest.mark.ros] if b.path in PAGES_WITH_NODES else [], id=b.where)
    for b in BLOCKS if b.runs or b.mode == "covered-by"])
def test_block_runs(block, page_of):
    """Catches a documented command, call or output that drifted from the code: a renamed
    option, a changed number in an asserted example, a node that no longer starts from the
    documented command line, a covered-by pointing at a test that was removed."""
    page_of(block).run_through(block)


def test_every_fence_names_its_language():
    """Catches a bare ``` fence, which would be neither run nor declared as output."""
    bare = [block.where for block in BLOCKS if not block.language]
    assert not bare, f"fences without a language (use text for output): {bare}"


def test_the_docs_have_blocks_of_every_kind():
    """Catches the extractor silently finding nothing (a changed fence regex, a wrong glob)."""
    kinds = {(block.language, block.mode) for block in BLOCKS}
    for kind in [("python", None), ("bash", None), ("console", None), ("bash", "background"),
                 ("bash", "covered-by")]:
        assert kind in kinds, kind
    assert ROOT / "README.md" in {block.path for block in BLOCKS if block.runs}


def test_the_extractor_reads_fences_directives_and_console_output(tmp_path):
    """Catches the parser mis-reading a block: a directive attached to the wrong block, a
    tilde fence or a longer fence closed early, console output taken for a command."""
    page = tmp_path / "page.md"
    page.write_text("text\n\n<!-- doc-test: write a.yaml -->\n```yaml\nk: 1\n```\n\n"
                    "````bash\necho one \\\n  two\n```\nstill inside\n````\n"
                    "~~~console\n$ echo hi\nhi\n...\n~~~\n")
    import doc_blocks
    blocks = doc_blocks.extract(page)
    assert [(b.line, b.language, b.mode) for b in blocks] == [
        (4, "yaml", "write"), (8, "bash", None), (14, "console", None)]
    assert blocks[0].argument == "a.yaml" and blocks[0].text == "k: 1\n"
    assert command_lines(blocks[1].text) == ["echo one    two", "```", "still inside"]
    assert console_parts(blocks[2].text) == ("echo hi\n", ["hi"])
    assert printed("error: .../bfv.yaml: bad", ["error:  /x/y/bfv.yaml:   bad"])
    assert not printed("error: .../bfv.yaml: bad", ["error: /x/bft.yaml: bad"])
    page.write_text("<!-- doc-test: run-please x -->\n```bash\ntrue\n```\n")
    with pytest.raises(ValueError, match="page.md:1: doc-test mode 'run-please'"):
        doc_blocks.extract(page)
    page.write_text("<!-- doc-test: write x -->\n\n```bash\ntrue\n```\n")
    with pytest.raises(ValueError, match="just before a fence"):
        doc_blocks.extract(page)
