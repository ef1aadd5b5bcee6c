from setuptools import setup

package_name = "adrl_agent_node"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", ["config/agent_params.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="adrl maintainers",
    maintainer_email="maintainers@adrl.dev",
    description="One adrl learning agent (Sarsa, Sarsa-AD, JAL, JAL-AD or a plugin learner) per process.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["agent_node = adrl_agent_node.agent_node:main"]},
)
