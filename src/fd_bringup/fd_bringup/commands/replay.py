"""``ros2_ws/fdsim replay BAG``: republish a recorded bag (with its ``/clock``), so any node
can run against it.

Messages go out serialised, exactly as recorded, on their recorded topics with the QoS the
bag stores for them (the lockstep streams are re-latched: transient-local), in bag-time
order. ``--rate R`` plays R times as fast as recorded (1: the recorded timing); ``--rate 0``
plays as fast as possible. ``--clock`` publishes ``/clock`` = bag time before every new
timestamp, so nodes with ``use_sim_time`` follow the replay. ``--loop`` starts over at the
end (the clock then jumps back). Ctrl-C stops.
"""

from __future__ import annotations

import sys

from fd_common.schema import FdError

from fd_bringup.bag.replay import play, replay_topics
from fd_bringup.commands import parser
from fd_bringup.live import liveview


def _args(argv: list[str]):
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
    topics = replay_topics(args.bag, args.topics, clock=args.clock)   # BagError before ROS
    view = liveview.LiveView.for_bag(fox, args.bag) if fox is not None else None
    try:
        done = play(args.bag, topics, rate=args.rate, clock=args.clock, loop=args.loop,
                    delay=args.delay, wait_subscribers=args.wait_subscribers,
                    depth=args.depth, ros_args=ros_args, view=view, argv0=sys.argv[0])
    finally:
        if view is not None:
            view.close()
    if not args.quiet:
        print(f'replay: {done.messages} messages on {done.topics} topic(s) in '
              f'{done.seconds:.2f} s', flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
