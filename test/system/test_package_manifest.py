"""package.xml and setup.py describe the package as it is: every ROS interface package
the code imports is an exec_depend, and every executable points at a real main()."""
import importlib
import re
import xml.etree.ElementTree as ET

from ros_harness import REPO

SOURCES = [*(REPO / 'isle_academy_ros').rglob('*.py'), *(REPO / 'launch').glob('*.py')]


def exec_depends():
    root = ET.parse(REPO / 'package.xml').getroot()
    assert root.get('format') == '3'
    assert root.find('export/build_type').text == 'ament_python'
    return {e.text for e in root.findall('exec_depend')}


def test_every_imported_interface_package_is_an_exec_depend():
    imported = set()
    for path in SOURCES:
        imported |= set(re.findall(r'^\s*from ([a-z_]+_(?:msgs|srvs|interfaces))\.(?:msg|srv)',
                                   path.read_text(), re.MULTILINE))
    assert imported, 'the scan found no imports at all'
    assert imported - exec_depends() == set()


def test_every_executable_in_setup_py_has_a_main():
    text = (REPO / 'setup.py').read_text()
    table = dict(re.findall(r"'([a-z_]+)': '([a-z_.]+)'", text.split('EXECUTABLES = {')[1]
                            .split('}')[0]))
    assert {'trainee', 'arm_sim', 'bringup', 'recorder', 'replay'} <= set(table)
    for name, module in table.items():
        assert callable(importlib.import_module(f'isle_academy_ros.{module}').main), name
