from setuptools import setup

package_name = "adrl_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="adrl maintainers",
    maintainer_email="maintainers@adrl.dev",
    description="Shared ROS 2 adapters of adrl.",
    license="Apache-2.0",
)
