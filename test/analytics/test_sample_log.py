"""The analytics' compact sample store: every sample back, in stamp order, across chunks."""
import numpy as np

from isle_academy_ros.analytics.sample_log import SampleLog


def test_samples_come_back_in_stamp_order_with_ties_in_arrival_order_across_chunks():
    log = SampleLog(2)
    n = SampleLog.CHUNK_ROWS * 2 + 17
    stamps = [(i * 7919) % 1000 for i in range(n)]        # shuffled, with many ties
    for i, stamp in enumerate(stamps):
        log.append(stamp, (i, -i))
    assert len(log) == n
    got_stamps, rows = log.ordered()
    expected = sorted(range(n), key=lambda i: stamps[i])  # sorted() is stable
    assert got_stamps.tolist() == [stamps[i] for i in expected]
    assert rows[:, 0].tolist() == expected and rows[:, 1].tolist() == [-i for i in expected]


def test_a_sample_costs_eight_bytes_a_number():
    log = SampleLog(6)
    for i in range(SampleLog.CHUNK_ROWS * 3):
        log.append(i, np.full(6, 0.1))
    chunks = log._full + [(log._stamps, log._rows)]
    kept = sum(s.nbytes + r.nbytes for s, r in chunks)
    assert kept == 3 * SampleLog.CHUNK_ROWS * (8 + 6 * 8)     # 56 bytes a sample


def test_the_final_recompute_in_slices_gives_the_sums_of_one_batch():
    """A run longer than one recompute slice: the motion sums are exact (in quanta), so
    the slices change nothing."""
    from isle_academy_ros.analytics.scoring import RECOMPUTE_SLICE, MotionTally
    from isle_academy_ros.robot.kinematics import PSM_CHAIN, link_frames_batch
    rng = np.random.default_rng(3)
    q = np.cumsum(rng.normal(0, 1e-3, (RECOMPUTE_SLICE * 2 + 123, PSM_CHAIN.dof)), axis=0)
    q[:, 2] += 0.12
    whole, sliced = MotionTally(), MotionTally()
    whole.add_batch(link_frames_batch(PSM_CHAIN, q))
    for start in range(0, len(q), RECOMPUTE_SLICE):
        sliced.add_batch(link_frames_batch(PSM_CHAIN, q[start:start + RECOMPUTE_SLICE]))
    assert (whole.link_translation_m, whole.link_rotation_rad, whole.tip_path_m) == \
        (sliced.link_translation_m, sliced.link_rotation_rad, sliced.tip_path_m)
