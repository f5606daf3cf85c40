from glob import glob

from setuptools import find_packages, setup

package_name = 'fd_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/scenarios', glob('config/scenarios/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/foxglove', glob('foxglove/*.json')),
    ],
    package_data={package_name: ['py.typed']},
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='fd maintainers',
    maintainer_email='fd-maintainers@example.org',
    description=(
        'Bring-up of the fd graph: lockstep master, composed container, recorder, replay, '
        'analysis, studies.'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'lockstep_master = fd_bringup.master:main',
            'recorder = fd_bringup.bag.recorder:main',
            'replay = fd_bringup.commands.replay:main',
            'composed = fd_bringup.composed:main',
            'fdsim = fd_bringup.cli:main',
            'fault_relay = fd_bringup.faults.relay:main',
            'foxglove_bridge = fd_bringup.live.foxglove_bridge:main',
        ],
    },
)
