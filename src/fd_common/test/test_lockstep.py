"""Lockstep bookkeeping without rclpy: readiness by DDS matching."""

from __future__ import annotations

from fd_common.lockstep import decode_matching, encode_matching, matching_missing

READY = [('/plant/working_space', 1, 2), ('/rr/valve_current', 1, 1)]


def test_report_round_trip_and_malformed_pairs_skipped():
    ends = [('sub', '/rr/valve_current', 1), ('pub', '/rr/friction_force', 2)]
    pairs = encode_matching(ends)
    assert pairs == sorted(pairs)
    assert sorted(decode_matching(pairs)) == sorted(ends)
    assert decode_matching([('pub', '1'), ('x /a', '1'), ('pub /a', 'two'), ('sub /b', '3')]) \
        == [('sub', '/b', 3)]


def test_every_endpoint_of_a_listed_topic_needs_all_its_peers():
    reports = {'/plant': [('pub', '/plant/working_space', 2)],
               '/controller': [('sub', '/plant/working_space', 1),
                               ('pub', '/rr/valve_current', 1)],
               '/rr/drive': [('sub', '/rr/valve_current', 1)]}
    assert matching_missing(READY, reports, reports) == []
    # the graph counts may already show the second subscriber that DDS has not matched yet
    short = dict(reports, **{'/plant': [('pub', '/plant/working_space', 1)]})
    assert matching_missing(READY, short) == [
        '/plant: pub /plant/working_space matched 1/2 subscribers']
    unmatched = dict(reports, **{'/rr/drive': [('sub', '/rr/valve_current', 0)]})
    assert matching_missing(READY, unmatched) == [
        '/rr/drive: sub /rr/valve_current matched 0/1 publishers']


def test_a_node_that_has_not_reported_is_waited_for():
    assert matching_missing(READY, {}, ['/road']) == ['/road: no matching report']


def test_topics_off_the_list_are_not_waited_for():
    # e.g. an observer with an incompatible QoS that DDS will never match
    reports = {'/plant': [('pub', '/plant/state', 0), ('sub', '/road/profile', 0)]}
    assert matching_missing(READY, reports, ['/plant']) == []


def test_run_summary_round_trips_through_the_ready_dir(tmp_path, monkeypatch):
    from fd_common import startup
    assert startup.read_result(tmp_path) is None
    monkeypatch.setenv(startup.READY_DIR_ENV, str(tmp_path))
    startup.write_result({'step': 10, 'wall_time': 1.5})
    assert startup.read_result(tmp_path) == {'step': 10, 'wall_time': 1.5}
    (tmp_path / startup.RESULT_FILE).write_text('not json')
    assert startup.read_result(tmp_path) is None
