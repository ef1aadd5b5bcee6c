from setuptools import setup

package_name = "adrl_recorder_node"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", ["config/recorder_params.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="adrl maintainers",
    maintainer_email="maintainers@adrl.dev",
    description="Records adrl runs to MCAP in rosbag2's layout and replays them.",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "recorder_node = adrl_recorder_node.recorder_node:main",
        "replay_node = adrl_recorder_node.replay_node:main",
    ]},
)
