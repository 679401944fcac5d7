"""Helpers for the real-browser tests: Debian's Chromium driven by Playwright (never a downloaded browser)."""

import os
import re
import shutil
import socket
import time

import pytest

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run"]


def chromium_path() -> str:
    path = shutil.which("chromium")
    if path is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (.ci/run installs Debian's chromium)")
        pytest.skip("Debian's chromium is not installed (apt-get install chromium)")
    return path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(predicate, timeout: float = 60.0, interval: float = 0.1, what: str = "condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def readout(page, name: str) -> str:
    return page.locator(f"#readout-{name}").inner_text(timeout=30_000)


def control_row(page, label: str):
    """The row of the control labelled exactly `label` (its innermost flex row: a folder is a flex box too)."""
    exact = page.locator("label").filter(has_text=re.compile(f"^{re.escape(label)}$")).first
    return exact.locator("xpath=ancestor::div[contains(concat(' ', @class, ' '), ' mantine-Flex-root ')][1]")


def number_box(page, label: str):
    """The number input beside a control's label (sliders have one too)."""
    return control_row(page, label).locator("input.mantine-NumberInput-input").first


def text_box(page, label: str):
    return control_row(page, label).locator("input").first


def type_into(locator, value: str) -> None:
    locator.click()
    locator.fill(value)
    locator.press("Enter")


def choose(page, label: str, option: str) -> None:
    """Pick an option of the dropdown beside a label."""
    text_box(page, label).click()
    page.get_by_role("option", name=option, exact=True).click()
