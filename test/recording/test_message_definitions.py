"""Message definitions: the ros2msg schema text rosbag2 writes, and RIHS01 type hashes."""
import array
import io

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from mcap_ros2.decoder import DecoderFactory

from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.recording.definitions import (DefinitionCache, ament_share_directory,
                                                    msg_dependencies, split_type_name)
from isle_academy_ros.recording.errors import DefinitionNotFoundError

prepare_ros_environment()

from builtin_interfaces.msg import Duration, Time  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from geometry_msgs.msg import Point, Pose, PoseStamped, TwistStamped  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Imu, JointState  # noqa: E402
from std_msgs.msg import ColorRGBA, Header, String  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

SEP = '=' * 80


def msg_file(package, name):
    return (ament_share_directory(package) / 'msg' / f'{name}.msg').read_text()


def block(resource, package, name):
    return f'\n{SEP}\nMSG: {resource}\n' + msg_file(package, name)


def test_joint_state_schema_is_its_own_text_then_header_then_time():
    expected = (msg_file('sensor_msgs', 'JointState')
                + block('std_msgs/Header', 'std_msgs', 'Header')
                + block('builtin_interfaces/Time', 'builtin_interfaces', 'Time'))
    assert DefinitionCache().full_text('sensor_msgs/msg/JointState') == expected


def test_relative_field_types_take_the_package_of_the_message_that_uses_them():
    expected = (msg_file('geometry_msgs', 'PoseStamped')
                + block('geometry_msgs/Pose', 'geometry_msgs', 'Pose')
                + block('geometry_msgs/Point', 'geometry_msgs', 'Point')
                + block('geometry_msgs/Quaternion', 'geometry_msgs', 'Quaternion')
                + block('std_msgs/Header', 'std_msgs', 'Header')
                + block('builtin_interfaces/Time', 'builtin_interfaces', 'Time'))
    assert DefinitionCache().full_text('geometry_msgs/msg/PoseStamped') == expected


def test_a_dependency_used_twice_is_written_once():
    text = DefinitionCache().full_text('visualization_msgs/msg/MarkerArray')
    headers = [line for line in text.splitlines() if line.startswith('MSG: ')]
    assert len(headers) == len(set(headers))
    assert 'MSG: geometry_msgs/Point' in headers and 'MSG: builtin_interfaces/Duration' in headers


def test_a_type_without_dependencies_is_its_file_verbatim():
    assert DefinitionCache().full_text('std_msgs/msg/String') == msg_file('std_msgs', 'String')


def fake_share(tmp_path, files):
    for relative, text in files.items():
        path = tmp_path / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)

    def share(package):
        if package == 'builtin_interfaces':
            return ament_share_directory(package)
        if not (tmp_path / package).is_dir():
            raise DefinitionNotFoundError(f"package '{package}' is not in the ament index")
        return tmp_path / package
    return share


SAMPLE = """# Header header  <- a comment, not a field
bool flag
string<=10 short_name
wstring wide
int32[3] triple
float64[] values
uint8[<=4] small
builtin_interfaces/Time stamp
Part[] parts   # relative, resolved in demo_msgs
Part[<=2] few
int8 LOWEST=-1
string GREETING="hello world"
"""


def test_bounded_strings_arrays_and_constants_are_no_dependencies_but_builtin_types_are(tmp_path):
    cache = DefinitionCache(fake_share(tmp_path, {'demo_msgs/msg/Sample.msg': SAMPLE,
                                                  'demo_msgs/msg/Part.msg': 'float64 x\n'}))
    assert msg_dependencies(SAMPLE, 'demo_msgs') == ['builtin_interfaces/Time', 'demo_msgs/Part']
    assert cache.full_text('demo_msgs/msg/Sample') == (
        SAMPLE + block('builtin_interfaces/Time', 'builtin_interfaces', 'Time')
        + f'\n{SEP}\nMSG: demo_msgs/Part\nfloat64 x\n')


def test_type_names_are_accepted_with_and_without_the_msg_namespace():
    assert split_type_name('std_msgs/msg/Header') == ('std_msgs', 'Header')
    assert split_type_name('std_msgs/Header') == ('std_msgs', 'Header')


@pytest.mark.parametrize('name', ['JointState', 'sensor_msgs/srv/JointState', 'a/b/c/d', ''])
def test_a_malformed_type_name_is_refused(name):
    with pytest.raises(DefinitionNotFoundError, match='not a message type name'):
        DefinitionCache().full_text(name)


def test_a_missing_definition_file_names_the_file(tmp_path):
    cache = DefinitionCache(fake_share(tmp_path, {'demo_msgs/msg/Uses.msg': 'Gone g\n'}))
    with pytest.raises(DefinitionNotFoundError, match=r'cannot read .*demo_msgs/msg/Gone\.msg'):
        cache.full_text('demo_msgs/msg/Uses')


def test_an_unknown_package_is_reported_as_not_in_the_ament_index():
    with pytest.raises(DefinitionNotFoundError, match='not in the ament index'):
        DefinitionCache().full_text('no_such_msgs/msg/Thing')


def test_the_type_hash_comes_from_the_json_description():
    import json
    description = json.loads((ament_share_directory('sensor_msgs') / 'msg'
                              / 'JointState.json').read_text())
    expected = next(h['hash_string'] for h in description['type_hashes']
                    if h['type_name'] == 'sensor_msgs/msg/JointState')
    assert DefinitionCache().type_hash('sensor_msgs/msg/JointState') == expected
    assert expected.startswith('RIHS01_') and len(expected) == 7 + 64


def test_without_a_json_description_the_advertised_hash_is_used(tmp_path):
    cache = DefinitionCache(fake_share(tmp_path, {'demo_msgs/msg/Part.msg': 'float64 x\n'}))
    advertised = 'RIHS01_' + 'ab' * 32
    assert cache.type_hash('demo_msgs/msg/Part', advertised) == advertised
    assert cache.type_hash('demo_msgs/msg/Part', 'INVALID') == ''
    assert cache.definition('demo_msgs/msg/Part').type_hash == ''


def stamp():
    return Header(stamp=Time(sec=17, nanosec=250), frame_id='psm1_base')


SAMPLES = {
    'std_msgs/msg/String': String(data='peg transfer'),
    'sensor_msgs/msg/JointState': JointState(
        header=stamp(), name=['outer_yaw', 'outer_pitch'], position=[0.1, -0.2],
        velocity=[0.0, 0.5], effort=[1.0, 2.0]),
    'sensor_msgs/msg/JointState#empty': JointState(header=stamp(), name=['j'], position=[0.3]),
    'geometry_msgs/msg/PoseStamped': PoseStamped(header=stamp(), pose=Pose(
        position=Point(x=0.1, y=0.2, z=-0.3))),
    'geometry_msgs/msg/TwistStamped': TwistStamped(header=stamp()),
    'sensor_msgs/msg/Imu': Imu(header=stamp(),
                               orientation_covariance=[float(i) for i in range(9)]),
    'diagnostic_msgs/msg/DiagnosticArray': DiagnosticArray(header=stamp(), status=[
        DiagnosticStatus(level=DiagnosticStatus.WARN, name='arm_sim', message='slow',
                         hardware_id='psm1', values=[KeyValue(key='rate_hz', value='480')])]),
    'visualization_msgs/msg/MarkerArray': MarkerArray(markers=[Marker(
        header=stamp(), ns='pegs', id=3, type=Marker.SPHERE, lifetime=Duration(sec=2),
        color=ColorRGBA(r=1.0, a=1.0), points=[Point(x=1.0), Point(y=2.0)], text='peg')]),
    'rosgraph_msgs/msg/Clock': Clock(clock=Time(sec=5, nanosec=6)),
}


def assert_same(original, decoded, where='msg'):
    """Field-by-field comparison of an rclpy message with an mcap_ros2 decoded one."""
    for field in original.get_fields_and_field_types():
        a, b = getattr(original, field), getattr(decoded, field)
        path = f'{where}.{field}'
        if hasattr(a, 'get_fields_and_field_types'):
            assert_same(a, b, path)
        elif isinstance(a, (list, tuple)) and a and hasattr(a[0], 'get_fields_and_field_types'):
            assert len(a) == len(b), path
            for i, (x, y) in enumerate(zip(a, b)):
                assert_same(x, y, f'{path}[{i}]')
        elif isinstance(a, bytes) and isinstance(b, int):  # a `byte` field
            assert a == bytes([b]), path
        elif isinstance(a, (list, tuple, array.array, np.ndarray, bytes)):
            assert list(a) == list(b), path
        else:
            assert a == b, path


@pytest.mark.parametrize('key', sorted(SAMPLES))
def test_the_schema_text_lets_mcap_ros2_decode_a_message_serialised_by_rclpy(key):
    type_name = key.split('#')[0]
    original = SAMPLES[key]
    stream = io.BytesIO()
    writer = Writer(stream)
    writer.start(profile='ros2')
    schema = writer.register_schema(type_name, 'ros2msg',
                                    DefinitionCache().full_text(type_name).encode())
    channel = writer.register_channel('/sample', 'cdr', schema)
    writer.add_message(channel, 1, serialize_message(original), 1)
    writer.finish()
    stream.seek(0)
    decoded = [m for *_, m in make_reader(stream, decoder_factories=[DecoderFactory()])
               .iter_decoded_messages()]
    assert len(decoded) == 1
    assert_same(original, decoded[0])

