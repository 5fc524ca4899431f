"""package.xml and setup.py describe the package as it is: every ROS interface package
the code imports is an exec_depend, and every executable points at a real main()."""
import importlib
import re
import xml.etree.ElementTree as ET
from importlib.metadata import entry_points

from isle_academy_ros.executables import EXECUTABLES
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
    """setup.py's entry points (as installed) are the package's table of executables."""
    installed = {(e.name, e.value) for e in entry_points(group='console_scripts')
                 if e.value.startswith('isle_academy_ros.')}
    assert installed == {(name, f'isle_academy_ros.{module}:main')
                         for name, module in EXECUTABLES.items()}
    assert {'trainee', 'arm_sim', 'bringup', 'recorder', 'replay'} <= set(EXECUTABLES)
    for name, module in EXECUTABLES.items():
        assert callable(importlib.import_module(f'isle_academy_ros.{module}').main), name
