"""``ros2_ws/fdsim replay BAG``: republish a recorded run, so any node can run against it.

Messages go out serialised, exactly as recorded, on their recorded topics with the QoS the
bag stores for them (the lockstep streams are re-latched: transient-local), in bag-time
order. ``--rate R`` plays R times as fast as recorded (1: the recorded timing); ``--rate 0``
plays as fast as possible. ``--clock`` publishes ``/clock`` = bag time before every new
timestamp, so nodes with ``use_sim_time`` follow the replay. ``--loop`` starts over at the
end (the clock then jumps back). Ctrl-C stops.
"""

from __future__ import annotations

import sys
import time

from fd_common.schema import FdError

from fd_bringup.bag.layout import BagError
from fd_bringup.bag.reader import iterate, topic_counts, topic_qos
from fd_bringup.cli import parser
from fd_bringup.live import liveview


def _args(argv: list[str] | None):
    ap = parser('replay', __doc__)
    ap.add_argument('bag', help='bag directory (run bag or segment), .mcap/.db3 file, or run '
                    'directory with a bag/ folder')
    ap.add_argument('--rate', type=float, default=1.0,
                    help='playback rate factor (default 1 = recorded timing; 0 = as fast as '
                    'possible)')
    ap.add_argument('--topics', nargs='+', default=None, metavar='TOPIC',
                    help='replay only these topics (default: all)')
    ap.add_argument('--clock', action='store_true', help='publish /clock from the bag time')
    ap.add_argument('--loop', action='store_true', help='start over at the end')
    ap.add_argument('--delay', type=float, default=0.5,
                    help='wait this long after creating the publishers (discovery) [s]')
    ap.add_argument('--wait-subscribers', type=int, default=0, metavar='N',
                    help='before starting, wait (up to 30 s) until the replayed topics have '
                    'N subscriptions in total')
    ap.add_argument('--depth', type=int, default=1000,
                    help='minimum KEEP_LAST depth of the publishers (default 1000)')
    ap.add_argument('--quiet', action='store_true', help='no summary line')
    liveview.add_options(ap)
    args, ros_args = ap.parse_known_args(argv)
    if args.rate < 0:
        raise FdError(f'--rate must be >= 0, got {args.rate:g}')
    return args, ros_args


def main(argv: list[str] | None = None) -> int:
    args, ros_args = _args(list(sys.argv[1:] if argv is None else argv))
    fox = liveview.options_from_args(args)         # a refused address: one line, before ROS
    counts = topic_counts(args.bag)          # BagError for a bad bag, before ROS
    if sum(n for _, n in counts.values()) == 0:
        raise BagError(f'{args.bag}: empty bag (no messages)')
    topics = list(counts) if args.topics is None else list(args.topics)
    for t in topics:
        if t not in counts:
            raise BagError(f'{args.bag}: topic {t} not in the bag (topics: '
                                 f'{", ".join(sorted(counts))})')
        if counts[t][1] == 0 and args.topics is not None:
            raise BagError(f'{args.bag}: topic {t} has no messages')
    if args.clock and '/clock' in topics:
        topics.remove('/clock')                     # we drive it ourselves
    conns = topic_qos(args.bag)
    view = liveview.LiveView.for_bag(fox, args.bag) if fox is not None else None

    import rclpy
    from fd_common.msgtypes import message_class
    from fd_common.qos import QOS_CLOCK
    from rclpy.executors import ExternalShutdownException
    from rosgraph_msgs.msg import Clock

    from fd_bringup.bag import bagqos
    rclpy.init(args=[sys.argv[0]] + ros_args)
    node = None
    sent = 0
    t_wall0 = time.monotonic()
    try:
        node = rclpy.create_node('fd_replay')
        from fd_common import sched
        sched.realtime_priority()   # it keeps the recorded timing: a realtime publisher
        pubs = {}
        for t in topics:
            mt, prof = conns[t]
            pubs[t] = node.create_publisher(message_class(mt), t,
                                            bagqos.from_bag(prof, args.depth))
        clock_pub = node.create_publisher(Clock, '/clock', QOS_CLOCK) if args.clock else None
        if args.wait_subscribers > 0:
            deadline = time.monotonic() + 30.0
            while time.monotonic() < deadline and rclpy.ok():
                if sum(p.get_subscription_count() for p in pubs.values()) >= \
                        args.wait_subscribers:
                    break
                time.sleep(0.02)
        time.sleep(max(0.0, args.delay))
        want = set(topics)
        t_wall0 = time.monotonic()
        while True:
            start_wall = time.monotonic()
            ts0 = None
            last_clock = -1
            for rec in iterate(args.bag, want, require=False):
                if not rclpy.ok():
                    break
                if ts0 is None:
                    ts0 = rec.timestamp
                if args.rate > 0:
                    target = start_wall + (rec.timestamp - ts0) * 1e-9 / args.rate
                    delay = target - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                if clock_pub is not None and rec.timestamp > last_clock:
                    last_clock = rec.timestamp
                    m = Clock()
                    m.clock.sec, m.clock.nanosec = divmod(rec.timestamp, 1_000_000_000)
                    clock_pub.publish(m)
                pubs[rec.topic].publish(rec.data)
                sent += 1
                if view is not None:
                    view.offer_record(rec)
            if not args.loop or not rclpy.ok():
                break
        time.sleep(0.3)     # let reliable samples reach late readers before tearing down
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if view is not None:
            view.close()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if not args.quiet:
        print(f'replay: {sent} messages on {len(topics)} topic(s) in '
              f'{time.monotonic() - t_wall0:.2f} s', flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
