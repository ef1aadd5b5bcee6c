from setuptools import setup

package_name = "adrl_oracle_node"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", ["config/oracle_params.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="adrl maintainers",
    maintainer_email="maintainers@adrl.dev",
    description="The cost oracle c(s, s') of adrl as a ROS 2 service.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["oracle_node = adrl_oracle_node.oracle_node:main"]},
)
