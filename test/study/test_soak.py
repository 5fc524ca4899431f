"""The soak's verdict: a node whose memory or descriptors grow within its sessions is
named, one that settles after warm-up is not; warm-up and the session's tail are left out."""
import json

import numpy as np

from isle_academy_ros.study.soak import Sample, SessionRecord, SoakBounds, node_trends, \
    report, rss_plot_png, verdict

MB = 1024 * 1024


def sessions_of(node, rss_of, fds_of=lambda t: 20, sessions=3, length_s=60.0):
    """Samples every second of ``sessions`` sessions of ``length_s``, back to back."""
    samples, spans = [], {}
    for k in range(sessions):
        start = k * (length_s + 5.0)
        spans[k] = (start, start + length_s)
        for t in np.arange(0.0, length_s, 1.0):
            samples.append(Sample(start + t, k, node, int(rss_of(t) * MB), int(fds_of(t))))
    return samples, spans


def test_steady_growth_is_found_and_a_warm_up_and_a_final_spike_are_not():
    bounds = SoakBounds(warmup_s=10.0, tail_s=3.0, max_rss_slope_mb_per_min=4.0)
    leaking, spans = sessions_of('leaky', lambda t: 80 + 6.0 * t / 60)       # 6 MB/min
    settling, _ = sessions_of('settles', lambda t: 80 - 60 * np.exp(-t / 2)   # warm-up
                              + (40 if t > 58 else 0))                         # the final
    trends = {t.node: t for t in node_trends(leaking + settling, spans, bounds)}
    assert abs(trends['leaky'].rss_slope_mb_per_min - 6.0) < 0.01
    assert abs(trends['settles'].rss_slope_mb_per_min) < 0.5
    assert trends['settles'].peak_rss_mb == 120.0 and trends['leaky'].sessions == 3
    assert [line.split(':')[0] for line in verdict(trends.values(), bounds)] == ['leaky']


def test_descriptors_gained_within_sessions_are_found():
    samples, spans = sessions_of('fd_leak', lambda t: 80, fds_of=lambda t: 20 + t // 4)
    [trend] = node_trends(samples, spans, SoakBounds(max_fd_growth=8))
    assert trend.fd_growth > 8
    assert 'open file descriptors' in verdict([trend], SoakBounds(max_fd_growth=8))[0]


def test_the_report_and_the_plot(tmp_path):
    samples, spans = sessions_of('analytics', lambda t: 80 + t / 60)
    records = [SessionRecord(k, 'wrist_articulation_1', a - 5, a, b, 0, 'passed', 1000, 0)
               for k, (a, b) in spans.items()]
    trends = node_trends(samples, spans)
    result = json.loads(json.dumps(report(trends, records, SoakBounds(), 200.0)))
    assert result['growth'] == [] and result['nodes'][0]['node'] == 'analytics'
    rss_plot_png(samples, records, tmp_path / 'rss.png', 'soak')
    assert (tmp_path / 'rss.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
