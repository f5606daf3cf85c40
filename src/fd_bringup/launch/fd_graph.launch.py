"""``ros2 launch fd_bringup fd_graph.launch.py scenario:=NAME``: the fd graph of a scenario.

The same processes and parameters as ``fdsim run`` (``fd_bringup.launch_table``): road,
plant, four drives, controller, optionally the recorder, and in lockstep the master, whose
exit (the run's end) shuts the launch down. Arguments: ``scenario``, ``variant``, ``mode``
(lockstep | realtime), ``process_model`` (per-node | composed), ``duration`` (s; empty: the
scenario's), ``bag`` (a folder to record into; empty: no recorder).
"""

from __future__ import annotations


def _actions(context, *args, **kwargs):  # noqa: ARG001 - launch's OpaqueFunction signature
    from fd_bringup.launch_table import launch_nodes  # noqa: PLC0415 (test_launch: only __future__ at the top)
    from launch.actions import EmitEvent, ExecuteProcess, RegisterEventHandler  # noqa: PLC0415 (launch/launch_ros: absent from the wheels env)
    from launch.event_handlers import OnProcessExit  # noqa: PLC0415 (launch/launch_ros: absent from the wheels env)
    from launch.events import Shutdown  # noqa: PLC0415 (launch/launch_ros: absent from the wheels env)
    from launch_ros.actions import Node  # noqa: PLC0415 (launch/launch_ros: absent from the wheels env)

    def arg(name: str) -> str:
        return context.launch_configurations.get(name, '')

    entries = launch_nodes(arg('scenario'), variant=arg('variant'), mode=arg('mode'),
                           process_model=arg('process_model'),
                           duration=float(arg('duration')) if arg('duration') else None,
                           bag=arg('bag'))
    actions = []
    for e in entries:
        if e.exe == 'composed':
            from launch_ros.substitutions import ExecutableInPackage  # noqa: PLC0415 (launch/launch_ros: absent from the wheels env)
            action = ExecuteProcess(cmd=[ExecutableInPackage(e.exe, e.pkg), *e.arguments],
                                    name='composed', output='screen')
        else:
            action = Node(package=e.pkg, executable=e.exe, name=e.name,
                          namespace=e.namespace, parameters=[e.parameters], output='screen')
        actions.append(action)
        if e.ends_run and arg('mode') == 'lockstep':
            actions.append(RegisterEventHandler(OnProcessExit(
                target_action=action, on_exit=[EmitEvent(event=Shutdown(
                    reason='the lockstep run has ended'))])))
    return actions


def generate_launch_description():
    from launch import LaunchDescription  # noqa: PLC0415 (launch/launch_ros: absent from the wheels env)
    from launch.actions import DeclareLaunchArgument, OpaqueFunction  # noqa: PLC0415 (launch/launch_ros: absent from the wheels env)

    return LaunchDescription([
        DeclareLaunchArgument('scenario', default_value='full_car_random_50',
                              description='scenario name (fdsim run --list) or YAML path'),
        DeclareLaunchArgument('variant', default_value='',
                              description='scenario variant, e.g. passive (empty: default)'),
        DeclareLaunchArgument('mode', default_value='lockstep',
                              choices=['lockstep', 'realtime'], description='time mode'),
        DeclareLaunchArgument('process_model', default_value='per-node',
                              choices=['per-node', 'composed'],
                              description='one process per node, or all in one'),
        DeclareLaunchArgument('duration', default_value='',
                              description='simulated time [s] (empty: the scenario\'s)'),
        DeclareLaunchArgument('bag', default_value='',
                              description='record into this folder (empty: no recorder)'),
        OpaqueFunction(function=_actions),
    ])
