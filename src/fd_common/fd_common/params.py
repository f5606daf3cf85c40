"""Parameters every node of the graph has (pure; used by nodes and the YAML validator)."""

from __future__ import annotations

import dataclasses

from fd_common.schema import ParamSpec


def common_specs(default_rate: float) -> list[ParamSpec]:
    """Parameters every node of the graph has."""
    return [
        ParamSpec('time_mode', 'str', 'lockstep', 'time mode: realtime (wall-clock timers) or '
                  'lockstep (event-driven on the sim-time barrier)',
                  choices=('realtime', 'lockstep'), read_only=True),
        ParamSpec('rate', 'float', float(default_rate), 'publishing / exchange rate of this node',
                  unit='Hz', lo=1.0, hi=10000.0, read_only=True),
        ParamSpec('exchange_rate', 'float', 500.0, 'exchange rate of the graph (the plant step); '
                  'lockstep step indices count periods of this rate', unit='Hz', lo=1.0,
                  hi=10000.0, read_only=True),
        ParamSpec('executor', 'str', 'events', 'executor when run as its own process: events '
                  '(rclpy.experimental.EventsExecutor, fastest) or single '
                  '(SingleThreadedExecutor)', choices=('events', 'single'), read_only=True),
        ParamSpec('stale_timeout', 'float', 0.05, 'age after which an input counts as stale '
                  '(realtime mode watchdog, checked every period; with qos_watchdog also the '
                  'QoS deadline and liveliness lease)', unit='s', lo=1e-3, hi=60.0,
                  read_only=True),
        ParamSpec('qos_watchdog', 'bool', True, 'realtime: watch the watched streams with DDS '
                  'as well (QoS deadline and MANUAL_BY_TOPIC liveliness of stale_timeout, on '
                  'both sides) besides the age check every period; false saves about 0.2 '
                  'core in the per-node graph (measured) and keeps the same detection bound; '
                  'a subscriber with it on only connects to publishers with it on',
                  read_only=True),
        ParamSpec('recover_count', 'int', 5, 'fresh messages needed to leave a stale/safe state',
                  lo=1, hi=10000, read_only=True),
        ParamSpec('intra_process', 'bool', False, 'lockstep only: hand messages to subscribers '
                  'in the same process without DDS while no subscriber outside the process is '
                  'matched (fd_common.intra; the composed bring-up sets it)', read_only=True),
        ParamSpec('capture_dir', 'str', '', 'lockstep only: keep what this node publishes on '
                  'the recorded topics in its own capture file in this folder, for the '
                  'recorder to write into the bag when the run ends (the bring-up sets it when '
                  'it records a lockstep run; fd_common.capture); empty: off', read_only=True),
        ParamSpec('capture_topics', 'str', '', 'the recorded topics when capture_dir is set: '
                  'the recorder\'s topics list (comma list, relative names in the root '
                  'namespace, * ? [ patterns); empty: the default recorded topics',
                  read_only=True),
        ParamSpec('diagnostics_period', 'float', 1.0, 'period of /diagnostics reports (0: off)',
                  unit='s', lo=0.0, hi=3600.0),
    ]


def node_schema(default_rate: float, specs) -> list[ParamSpec]:
    """The parameters a node declares: :func:`common_specs` and the node's own ``specs``; a
    node's own entry of a common name (the controller's ``rate``) replaces the common one
    in its place.
    The node (``FdNode``), the scenario validator and the generated docs all use this, so
    they agree on every name, default and descriptor."""
    merged: dict[str, ParamSpec] = {}
    for s in list(common_specs(default_rate)) + list(specs):
        merged[s.name] = s
    return list(merged.values())


def with_read_only(specs: list[ParamSpec], names) -> list[ParamSpec]:
    """``specs`` with the named entries made read-only at runtime (safety-critical)."""
    names = set(names)
    return [dataclasses.replace(s, read_only=True) if s.name in names else s for s in specs]
