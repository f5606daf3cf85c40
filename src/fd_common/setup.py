from glob import glob

from setuptools import find_packages, setup

package_name = 'fd_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    package_data={package_name: ['py.typed']},
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='fd maintainers',
    maintainer_email='fd-maintainers@example.org',
    description=(
        'Shared parameter schema, node helpers, QoS and lockstep plumbing for the fd graph.'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [

        ],
    },
)
