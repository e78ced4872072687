"""ament_python package: `colcon build` / `ros2 run transition_detector <exe>`, or `pip install -e .`."""

from glob import glob

from setuptools import setup

package_name = "transition_detector"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name, f"{package_name}.nodes", f"{package_name}.rostools", f"{package_name}.drivers",
              "msg_bridge"],
    package_data={package_name: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", glob("config/*.yaml")),
        (f"share/{package_name}/config/models", glob("config/models/*.joblib")),
        (f"share/{package_name}/config", glob("config/*.json")),
        (f"share/{package_name}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools", "numpy", "scipy", "scikit-learn", "PyYAML", "joblib", "rosbags", "mcap",
                      "mcap-ros2-support", "python-can", "matplotlib", "zstandard", "lz4"],
    # Camargo et al. 2021 trials are MATLAB tables: `pip install .[camargo]`
    extras_require={"camargo": ["mat-io"]},
    zip_safe=True,
    maintainer="transition_detector maintainers",
    maintainer_email="maintainers@transition-detector.invalid",
    description="Real-time locomotion-mode transition detection for a hip exoskeleton (ICF thresholds).",
    license="Apache-2.0",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            "transition-detector = transition_detector.cli:main",
            "detector = transition_detector.nodes.detector_node:main",
            "sensor_bridge = transition_detector.nodes.sensor_bridge:main",
            "recorder = transition_detector.nodes.recorder:main",
            "label = transition_detector.nodes.label:main",
        ],
    },
)
