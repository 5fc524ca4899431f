"""Fixtures of the console's browser tests: one graph per module (console_graph.py), one
headless Chromium page per test."""
import time

import pytest

from browser import Browser, browser_available
from console_graph import ConsoleGraph, open_page


@pytest.fixture(scope='module')
def console_graph(tmp_path_factory):
    why = browser_available()
    if why:
        pytest.skip(why)
    graph = ConsoleGraph(tmp_path_factory.mktemp('console_graph'))
    yield graph
    results = graph.close()
    unclean = [r for r in results if r[2] not in ('SIGINT', 'exited')]
    assert not unclean, f'processes that ignored SIGINT: {unclean}'


@pytest.fixture
def page(console_graph):
    browser = Browser()
    try:
        open_page(browser, console_graph)
        yield browser
    finally:
        browser.close()
        time.sleep(0.2)
