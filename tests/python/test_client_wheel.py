"""The staged anacal_client project builds into a pure wheel offline (pip wheel --no-deps
--no-build-isolation --no-index) in a temporary copy, the wheel carries the stubs, .pyi files and
py.typed with protobuf>=3.20 in its metadata, and it installs into a --system-site-packages venv
and imports there (away from the build tree).

Run by CTest with /usr/bin/python3 and PYTHONPATH=<build>/python.
"""
import email.parser
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
import zipfile

import anacal_client

STAGED = os.path.dirname(os.path.dirname(os.path.abspath(anacal_client.__file__)))


def clean_env():
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    env["PIP_NO_INDEX"] = "1"
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return env


class WheelTests(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        project = os.path.join(cls.tmp.name, "project")
        shutil.copytree(STAGED, project, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
        dist = os.path.join(cls.tmp.name, "dist")
        cls.build = subprocess.run(
            ["/usr/bin/python3", "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
             project, "-w", dist], capture_output=True, text=True, env=clean_env(), timeout=300)
        cls.wheels = [os.path.join(dist, f) for f in os.listdir(dist)] if os.path.isdir(dist) else []

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_wheel_builds_offline(self):
        self.assertEqual(self.build.returncode, 0, self.build.stdout + self.build.stderr)
        self.assertEqual([os.path.basename(w) for w in self.wheels], ["anacal_client-0.1.0-py3-none-any.whl"])

    def test_wheel_contents_and_metadata(self):
        self.assertTrue(self.wheels, self.build.stderr)
        with zipfile.ZipFile(self.wheels[0]) as z:
            names = set(z.namelist())
            meta_name = next(n for n in names if n.endswith(".dist-info/METADATA"))
            meta = email.parser.Parser().parsestr(z.read(meta_name).decode())
        for must in ["anacal_client/__init__.py", "anacal_client/client.py", "anacal_client/py.typed",
                     "anacal_client/_proto/anacal/v1/measure_pb2.py", "anacal_client/_proto/anacal/v1/measure_pb2.pyi",
                     "anacal_client/_proto/anacal/v1/jobs_pb2_grpc.py",
                     "anacal_client/_proto/grpc_health/v1/health_pb2_grpc.py",
                     "anacal_client/_proto/grpc_reflection/v1alpha/reflection_pb2.py"]:
            self.assertIn(must, names)
        self.assertFalse([n for n in names if n.startswith(("grpc/", "anacal/"))])
        self.assertEqual(meta["Name"].replace("-", "_"), "anacal_client")
        self.assertEqual(meta["Version"], "0.1.0")
        requires = meta.get_all("Requires-Dist")
        self.assertIn("protobuf>=3.20", [r.replace(" ", "").replace("(", "").replace(")", "") for r in requires])
        self.assertIn("grpcio", requires)

    def test_wheel_installs_into_a_venv(self):
        self.assertTrue(self.wheels, self.build.stderr)
        venv = os.path.join(self.tmp.name, "venv")
        env = clean_env()
        # No pip inside the venv (faster, and ensurepip may be absent): the system pip installs into it.
        subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", "--without-pip", venv],
                       check=True, env=env, timeout=120)
        py = os.path.join(venv, "bin", "python")
        site = subprocess.run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                              capture_output=True, text=True, check=True).stdout.strip()
        inst = subprocess.run(["/usr/bin/python3", "-m", "pip", "install", "--no-deps", "--no-index",
                               "--target", site, self.wheels[0]], capture_output=True, text=True, env=env,
                              timeout=300)
        self.assertEqual(inst.returncode, 0, inst.stdout + inst.stderr)
        out = subprocess.run([py, "-c", "import anacal_client, grpc; from anacal_client._proto.anacal.v1 "
                              "import measure_pb2; print(anacal_client.__file__); print(anacal_client.__version__)"],
                             capture_output=True, text=True, env=env, cwd=self.tmp.name, timeout=60)
        self.assertEqual(out.returncode, 0, out.stderr)
        path, version = out.stdout.split()
        self.assertTrue(path.startswith(venv), path)
        self.assertEqual(version, "0.1.0")

    def test_build_does_not_touch_the_staged_tree(self):
        self.assertFalse(os.path.exists(os.path.join(STAGED, "build")))
        self.assertFalse([n for n in os.listdir(STAGED) if n.endswith(".egg-info")])


if __name__ == "__main__":
    result = unittest.main(exit=False, verbosity=2).result
    if not result.wasSuccessful():
        sys.exit(1)
    sys.exit(77 if result.testsRun and len(result.skipped) == result.testsRun else 0)
