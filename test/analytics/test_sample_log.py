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
