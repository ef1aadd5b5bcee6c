from setuptools import setup

package_name = "adrl_env_node"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", ["config/env_params.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="adrl maintainers",
    maintainer_email="maintainers@adrl.dev",
    description=("The environment of adrl (navigation or box pushing): steps the world, assembles joint actions, "
                 "publishes states, transitions, the map and episode summaries."),
    license="Apache-2.0",
    entry_points={"console_scripts": ["env_node = adrl_env_node.env_node:main"]},
)
