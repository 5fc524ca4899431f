"""QoS profiles as rosbag2 Jazzy stores them, and the record / replay QoS rules."""
import pytest
from rosbags.rosbag2.metadata import parse_qos

from isle_academy_ros.recording.bag_qos import (INFINITE_NS, OfferedQos, dump_qos_profiles,
                                                load_qos_profiles, offer_for_replay,
                                                request_for_offers)
from isle_academy_ros.recording.errors import QosFormatError

LATCHED = OfferedQos(durability='transient_local')
STREAM = OfferedQos(history='keep_last', depth=10)
BEST_EFFORT = OfferedQos(reliability='best_effort')

EXPECTED_LATCHED_YAML = """\
- history: unknown
  depth: 0
  reliability: reliable
  durability: transient_local
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: automatic
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false"""


def test_a_profile_is_dumped_in_yaml_cpp_block_layout_with_string_enums():
    assert dump_qos_profiles([LATCHED]) == EXPECTED_LATCHED_YAML


def test_no_profile_dumps_as_an_empty_list():
    assert dump_qos_profiles([]) == '[]'
    assert load_qos_profiles('[]') == [] and load_qos_profiles('') == []


def test_rosbags_parses_the_channel_string_and_the_metadata_list_to_the_same_profiles():
    profiles = [STREAM, LATCHED, BEST_EFFORT]
    from_channel = parse_qos(dump_qos_profiles(profiles))
    from_metadata_yaml = parse_qos([p.as_dict() for p in profiles])
    assert from_channel == from_metadata_yaml
    assert [q.durability.name for q in from_channel] == ['VOLATILE', 'TRANSIENT_LOCAL', 'VOLATILE']
    assert from_channel[0].deadline == (9223372036, 854775807)


def test_profiles_round_trip_through_the_yaml_string():
    profiles = [STREAM, LATCHED, OfferedQos(deadline_ns=1_500_000_000, lifespan_ns=0)]
    assert load_qos_profiles(dump_qos_profiles(profiles)) == profiles


def test_profiles_of_bags_before_version_9_use_integer_enums():
    old = {'history': 1, 'depth': 5, 'reliability': 2, 'durability': 1,
           'deadline': {'sec': 0, 'nsec': 0}, 'lifespan': {'sec': 0, 'nsec': 0},
           'liveliness': 1, 'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
           'avoid_ros_namespace_conventions': False}
    assert load_qos_profiles([old]) == [OfferedQos(
        history='keep_last', depth=5, reliability='best_effort', durability='transient_local',
        deadline_ns=0, lifespan_ns=0, liveliness_lease_duration_ns=0)]


def test_infinite_durations_are_the_rmw_infinite_sec_nsec_pair():
    assert OfferedQos().as_dict()['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
    assert INFINITE_NS == 9223372036 * 10**9 + 854775807


@pytest.mark.parametrize('offers, expected', [
    ([STREAM, STREAM], ('reliable', 'volatile')),
    ([LATCHED], ('reliable', 'transient_local')),
    ([LATCHED, STREAM], ('reliable', 'volatile')),
    ([STREAM, BEST_EFFORT], ('best_effort', 'volatile')),
    ([], ('reliable', 'volatile')),
])
def test_the_recorder_requests_what_every_publisher_can_serve(offers, expected):
    assert request_for_offers(offers) == expected


def test_replay_keeps_a_latched_topic_latched_with_a_known_history_depth():
    offer = offer_for_replay([LATCHED])
    assert (offer.history, offer.depth, offer.durability) == ('keep_last', 10, 'transient_local')
    assert offer_for_replay([STREAM]).depth == 10
    assert offer_for_replay([OfferedQos(history='keep_last', depth=1)]).depth == 1


def test_replay_falls_back_to_the_default_offer_when_recorded_publishers_disagree():
    offer = offer_for_replay([LATCHED, BEST_EFFORT])
    assert (offer.reliability, offer.durability, offer.history) == \
        ('reliable', 'volatile', 'keep_last')


def test_an_unknown_policy_value_is_refused():
    with pytest.raises(QosFormatError, match="reliability: 'sometimes' is not one of"):
        OfferedQos(reliability='sometimes')


def test_a_profile_missing_a_key_is_refused():
    broken = LATCHED.as_dict()
    del broken['lifespan']
    with pytest.raises(QosFormatError, match='malformed QoS profile'):
        load_qos_profiles([broken])


def test_offered_qos_that_is_not_a_list_is_refused():
    with pytest.raises(QosFormatError, match='expected a list'):
        load_qos_profiles('history: keep_last')
