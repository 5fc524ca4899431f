"""docs/scenarios.md stays true to config/scenarios/: its table of exercises names every
scenario file and no other, each with the file's title and number of repetitions."""
import re

from isle_academy_ros.scenarios.definition import list_scenarios, load_scenario, scenario_path
from ros_harness import CONFIG, REPO

DIRECTORY = CONFIG / 'scenarios'
ROW = re.compile(r'^\| `(?P<name>[a-z0-9_]+)` \| (?P<title>[^|]+?) \| (?P<does>[^|]+?) \| '
                 r'(?P<repetitions>\d+)[^|]*\| (?P<fails>[^|]+?) \|$', re.MULTILINE)


def documented():
    text = (REPO / 'docs' / 'scenarios.md').read_text()
    return {m['name']: m for m in ROW.finditer(text)}


def test_the_table_names_every_scenario_file_and_no_other():
    assert set(documented()) == set(list_scenarios(DIRECTORY))


def test_each_row_has_its_files_title_and_repetitions():
    for name, row in documented().items():
        definition = load_scenario(scenario_path(name, DIRECTORY))
        assert row['title'] == definition.title, name
        assert int(row['repetitions']) == definition.repetitions, name


#: How the table says what fails a run at once.
FAILURE_WORDS = {'glass_broken': 'a broken pane', 'tower_detached': 'a tower torn off',
                 'object_fell': 'an object fallen off the table'}


def test_each_row_says_what_fails_the_run_at_once():
    for name, row in documented().items():
        definition = load_scenario(scenario_path(name, DIRECTORY))
        said = ', '.join(FAILURE_WORDS[e] for e in definition.failure_events) or '—'
        assert row['fails'] == said, name
