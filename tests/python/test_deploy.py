"""Lint of deploy/: YAML parses, Kubernetes manifests carry their required fields, compose and
systemd stop timeouts exceed the daemon's exit timeout, `systemd-analyze verify` on the unit,
`bash -n` on the scripts, the Slurm array script and the Indexed Job's script run by hand with a
fake anacal-cli (disjoint shards covering the list, existing outputs skipped), Dockerfile package
lists against scripts/setup-debian.sh and against the libraries the binaries link, every anacald
flag used against the contract (and the real `anacald --help` once built), and deploy/anacald.yaml
loaded by the real daemon.

Run by CTest with /usr/bin/python3; env: ANACAL_CLI, ANACALD (once the target exists),
PYTHONPATH=<build>/python.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

import yaml

SOURCE = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DEPLOY = os.path.join(SOURCE, "deploy")
ANACALD = os.environ.get("ANACALD", "")
ANACAL_CLI = os.environ.get("ANACAL_CLI", "")
# /tmp/daemon_contract.md: anacald's flags; YAML keys are the same names with '-' -> '_'.
CONTRACT_FLAGS = {
    "--config", "--listen", "--port-file", "--threads", "--max-queued", "--allowed-root", "--spool-dir",
    "--results-dir", "--max-pixels", "--max-upload-bytes", "--max-spool-bytes", "--max-message-bytes",
    "--upload-ttl", "--result-ttl", "--exit-timeout", "--estimator-config", "--set", "--tls-cert", "--tls-key",
    "--tls-client-ca", "--token-file", "--allow-insecure-remote", "--log-format", "--log-level", "--version"}
CONFIG_KEYS = {f[2:].replace("-", "_") for f in CONTRACT_FLAGS} - {"config", "version"} | {"allowed_roots"}
DEFAULT_EXIT_TIMEOUT = 60
# Packages the image build needs beyond scripts/setup-debian.sh's list (the wheel build).
BUILD_EXTRAS = {"python3-pip", "python3-setuptools", "python3-wheel"}
# setup-debian.sh's packages for tests, benchmarks and checks only: the image builds no tests.
TEST_ONLY = {"libgtest-dev", "libgmock-dev", "libbenchmark-dev", "fitsverify", "python3-numpy", "python3-astropy",
             "python3-matplotlib", "python3-yaml", "openssl"}
# Present in debian:bookworm-slim (Priority: required), so the runtime stage need not list them.
SLIM_BASE = {"libc6", "libgcc-s1", "libstdc++6", "zlib1g", "libzstd1", "liblzma5", "libbz2-1.0", "libcrypt1",
             "libselinux1", "libpcre2-8-0", "libsystemd0", "libgcrypt20", "libgpg-error0", "liblz4-1",
             "libcap2", "libudev1", "libacl1", "libattr1", "libtinfo6", "libdb5.3", "libaudit1",
             "libaudit-common", "libcap-ng0", "libpam0g", "libsemanage2", "libsepol2", "libsmartcols1",
             "libuuid1", "libblkid1", "libmount1", "libgmp10", "libhogweed6", "libnettle8", "libdebconfclient0",
             "libxxhash0", "libmd0", "libext2fs2", "libcom-err2", "libss2", "debconf", "dpkg", "tar",
             "base-files", "perl-base"}


def read(rel):
    with open(os.path.join(DEPLOY, rel), encoding="utf-8") as f:
        return f.read()


def yaml_docs(rel):
    return [d for d in yaml.safe_load_all(read(rel)) if d is not None]


def manifests():
    out = {}
    for name in sorted(os.listdir(os.path.join(DEPLOY, "k8s"))):
        if name.endswith((".yaml", ".yml")):
            for doc in yaml_docs(os.path.join("k8s", name)):
                out.setdefault(doc["kind"], []).append(doc)
    return out


def seconds(text):
    m = re.fullmatch(r"\s*(\d+)\s*(s|sec|m|min)?\s*", str(text))
    assert m, f"not a duration: {text!r}"
    return int(m.group(1)) * (60 if m.group(2) in ("m", "min") else 1)


def systemd_unit(text):
    sections, current = {}, None
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith(("#", ";")):
            continue
        if line.startswith("["):
            current = sections.setdefault(line.strip("[]"), {})
            continue
        key, _, value = line.partition("=")
        current.setdefault(key.strip(), []).append(value.strip())
    return sections


def is_health_probe(cmd):
    return bool(cmd) and os.path.basename(cmd[0]) == "anacal-cli" and cmd[-1] == "health" and "--server" in cmd


def dockerfile_stages():
    """{stage: [apt packages]} from the RUN apt-get install lines of each FROM block."""
    text = read("Dockerfile").replace("\\\n", " ")
    stages, current = {}, None
    for line in text.splitlines():
        m = re.match(r"\s*FROM\s+(\S+)(?:\s+AS\s+(\S+))?", line, re.I)
        if m:
            current = m.group(2) or m.group(1)
            stages[current] = []
            continue
        m = re.search(r"apt-get install ([^&]*)", line)
        if m and current:
            stages[current] += [t for t in m.group(1).split() if not t.startswith("-")]
    return stages


def setup_debian_packages():
    with open(os.path.join(SOURCE, "scripts", "setup-debian.sh")) as f:
        text = f.read()
    body = re.search(r"packages=\((.*?)\n\)", text, re.S).group(1)
    return {t for line in body.splitlines() for t in line.split("#")[0].split()}


def daemon_invocations():
    """Every anacald argument list used in deploy/ (the image's CMD, compose, systemd, k8s, Slurm)."""
    out = {}
    text = read("Dockerfile")
    self_check = json.loads(re.search(r"^ENTRYPOINT (\[.*\])", text, re.M).group(1))
    assert self_check == ["/opt/anacal/bin/anacal-entrypoint"], self_check
    entry = read("entrypoint.sh").replace("\\\n", " ")
    default = re.search(r'exec "\$prefix/bin/anacald" (--config .*)', entry).group(1)
    out["entrypoint default"] = default.replace('"${ANACALD_CONFIG:-/etc/anacal/anacald.yaml}"',
                                                "/etc/anacal/anacald.yaml").split()
    out["compose"] = yaml_docs("compose.yaml")[0]["services"]["anacald"]["command"]
    unit = systemd_unit(read("systemd/anacald.service"))
    out["systemd"] = unit["Service"]["ExecStart"][0].split()[1:]
    for dep in manifests()["Deployment"]:
        for c in dep["spec"]["template"]["spec"]["containers"]:
            out["k8s " + c["name"]] = c.get("args", [])
    pool = read("slurm/node-pool.sh").replace("\\\n", " ")
    out["node-pool.sh"] = re.search(r"exec \"\$0\" (.*?)'", pool).group(1).split()
    return out


class YamlAndManifests(unittest.TestCase):
    def test_every_yaml_file_parses(self):
        files = []
        for root, _, names in os.walk(DEPLOY):
            files += [os.path.join(root, n) for n in names if n.endswith((".yaml", ".yml"))]
        self.assertGreaterEqual(len(files), 6)
        for path in files:
            with open(path) as f:
                docs = [d for d in yaml.safe_load_all(f) if d is not None]
            self.assertTrue(docs, path)

    def test_daemon_configs_use_known_keys(self):
        cm = manifests()["ConfigMap"][0]
        for name, cfg in (("deploy/anacald.yaml", yaml_docs("anacald.yaml")[0]),
                          ("k8s ConfigMap", yaml.safe_load(cm["data"]["anacald.yaml"]))):
            unknown = set(cfg) - CONFIG_KEYS
            self.assertFalse(unknown, f"{name}: unknown anacald keys {unknown}")
            self.assertIn("allowed_roots", cfg, name)

    def test_kubernetes_objects_have_required_fields(self):
        kinds = manifests()
        for kind in ("Deployment", "Service", "Job", "ConfigMap"):
            self.assertIn(kind, kinds)
        for docs in kinds.values():
            for d in docs:
                self.assertTrue(d.get("apiVersion") and d.get("metadata", {}).get("name"), d.get("kind"))

    def test_deployment(self):
        dep = manifests()["Deployment"][0]
        self.assertEqual(dep["apiVersion"], "apps/v1")
        spec = dep["spec"]
        labels = spec["template"]["metadata"]["labels"]
        self.assertLessEqual(spec["selector"]["matchLabels"].items(), labels.items())
        pod = spec["template"]["spec"]
        cm = manifests()["ConfigMap"][0]
        exit_timeout = yaml.safe_load(cm["data"]["anacald.yaml"]).get("exit_timeout", DEFAULT_EXIT_TIMEOUT)
        self.assertGreater(pod["terminationGracePeriodSeconds"], seconds(exit_timeout))
        self.assertTrue(pod["securityContext"]["runAsNonRoot"])
        (c,) = pod["containers"]
        self.assertTrue(c["image"])
        # Native gRPC probes on the daemon's port; readiness tolerates missed checks (it flapped
        # with failureThreshold 1); the threads follow the CPU request.
        for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
            self.assertEqual(c[probe]["grpc"]["port"], 50051, c[probe])
            self.assertGreaterEqual(c[probe]["failureThreshold"], 3, probe)
        (threads,) = [e for e in c["env"] if e["name"] == "ANACALD_THREADS"]
        self.assertEqual(threads["valueFrom"]["resourceFieldRef"]["resource"], "requests.cpu")
        self.assertEqual(threads["valueFrom"]["resourceFieldRef"]["containerName"], c["name"])
        for part in ("requests", "limits"):
            self.assertIn("cpu", c["resources"][part])
            self.assertIn("memory", c["resources"][part])
        self.assertIn(50051, [p["containerPort"] for p in c["ports"]])
        mounted = {v["name"] for v in c["volumeMounts"]}
        volumes = {v["name"]: v for v in pod["volumes"]}
        self.assertLessEqual(mounted, set(volumes))
        self.assertEqual(volumes["config"]["configMap"]["name"], cm["metadata"]["name"])

    def test_headless_service_selects_the_pods(self):
        svc = manifests()["Service"][0]
        dep = manifests()["Deployment"][0]
        self.assertEqual(svc["spec"]["clusterIP"], "None")
        self.assertLessEqual(svc["spec"]["selector"].items(), dep["spec"]["template"]["metadata"]["labels"].items())
        port_names = {p["name"] for p in dep["spec"]["template"]["spec"]["containers"][0]["ports"]}
        (port,) = svc["spec"]["ports"]
        self.assertEqual(port["port"], 50051)
        self.assertIn(port["targetPort"], port_names | {50051})

    def test_indexed_job(self):
        job = manifests()["Job"][0]
        self.assertEqual(job["apiVersion"], "batch/v1")
        spec = job["spec"]
        self.assertEqual(spec["completionMode"], "Indexed")
        pod = spec["template"]["spec"]
        self.assertIn(pod["restartPolicy"], ("Never", "OnFailure"))
        (c,) = pod["containers"]
        env = {e["name"]: e["value"] for e in c["env"]}
        self.assertEqual(int(env["SHARD_COUNT"]), spec["completions"])
        script = c["args"][0]
        self.assertIn("JOB_COMPLETION_INDEX", script)
        self.assertIn("anacal-cli measure --local", script)
        cm = manifests()["ConfigMap"][0]
        self.assertIn("files.txt", cm["data"])

    def test_compose(self):
        svc = yaml_docs("compose.yaml")[0]["services"]["anacald"]
        test = svc["healthcheck"]["test"]
        self.assertEqual(test[0], "CMD")
        self.assertTrue(is_health_probe(test[1:]), test)
        exit_timeout = yaml_docs("anacald.yaml")[0].get("exit_timeout", DEFAULT_EXIT_TIMEOUT)
        self.assertGreater(seconds(svc["stop_grace_period"]), seconds(exit_timeout))
        for p in svc["ports"]:
            self.assertTrue(str(p).startswith("127.0.0.1:"), f"compose publishes {p} beyond loopback")


class Systemd(unittest.TestCase):
    def test_unit_fields(self):
        unit = systemd_unit(read("systemd/anacald.service"))
        s = unit["Service"]
        # Started = answering health on the configured socket (Type=exec + a readiness wait).
        self.assertEqual(s["Type"], ["exec"])
        (post,) = s["ExecStartPost"]
        socket = [a for a in yaml_docs("anacald.yaml")[0]["listen"] if a.startswith("unix:")][0]
        self.assertIn(f"--server {socket} health", post)
        self.assertIn("exit 1", post)
        exit_timeout = yaml_docs("anacald.yaml")[0].get("exit_timeout", DEFAULT_EXIT_TIMEOUT)
        self.assertGreater(seconds(s["TimeoutStopSec"][0]), seconds(exit_timeout))
        self.assertNotEqual(s["User"], ["root"])
        for key, value in (("NoNewPrivileges", "yes"), ("ProtectSystem", "strict"), ("PrivateTmp", "yes"),
                           ("KillSignal", "SIGTERM")):
            self.assertEqual(s.get(key), [value], key)
        self.assertIn("/etc/anacal/anacald.yaml", s["ExecStart"][0])
        self.assertEqual(unit["Install"]["WantedBy"], ["multi-user.target"])

    def test_systemd_analyze_verify(self):
        tool = shutil.which("systemd-analyze")
        if not tool:
            self.skipTest("systemd-analyze is not installed: `systemd-analyze verify` not run")
        with tempfile.TemporaryDirectory() as tmp:
            exe = os.path.join(tmp, "anacald")
            if ANACALD and os.access(ANACALD, os.X_OK):
                os.symlink(ANACALD, exe)
            else:
                with open(exe, "w") as f:
                    f.write("#!/bin/sh\nexit 0\n")
                os.chmod(exe, 0o755)
            unit = os.path.join(tmp, "anacald.service")
            with open(unit, "w") as f:
                f.write(read("systemd/anacald.service").replace("/usr/local/bin/anacald", exe))
            out = subprocess.run([tool, "verify", unit], capture_output=True, text=True, timeout=120)
            # verify exits 0 on unknown keys and bad values too; any diagnostic about the unit fails.
            lines = [l for l in (out.stdout + out.stderr).splitlines() if "anacald.service" in l]
            self.assertEqual(out.returncode, 0, out.stderr)
            self.assertEqual(lines, [])


class Scripts(unittest.TestCase):
    def scripts(self):
        out = []
        for root, _, names in os.walk(DEPLOY):
            out += [os.path.join(root, n) for n in names if n.endswith(".sh")]
        return out

    def test_bash_syntax(self):
        scripts = self.scripts()
        self.assertGreaterEqual(len(scripts), 2)
        for path in scripts:
            out = subprocess.run(["bash", "-n", path], capture_output=True, text=True)
            self.assertEqual(out.returncode, 0, f"{path}: {out.stderr}")
            self.assertTrue(os.access(path, os.X_OK), f"{path} is not executable")
        job_script = manifests()["Job"][0]["spec"]["template"]["spec"]["containers"][0]["args"][0]
        out = subprocess.run(["bash", "-n"], input=job_script, capture_output=True, text=True)
        self.assertEqual(out.returncode, 0, out.stderr)

    def test_python_driver_compiles(self):
        import py_compile

        with tempfile.TemporaryDirectory() as tmp:  # never write __pycache__ into the source tree
            py_compile.compile(os.path.join(DEPLOY, "slurm", "node_pool_driver.py"),
                               cfile=os.path.join(tmp, "driver.pyc"), doraise=True)


FAKE_CLI = r"""#!/usr/bin/env bash
# Fake anacal-cli: records "measure IMAGE OUT THREADS" and writes OUT; fails for images named *bad*.
set -euo pipefail
args=("$@"); image=""; out=""; threads=""
for ((i = 0; i < ${#args[@]}; i++)); do
  case "${args[i]}" in
    -o) out=${args[i+1]} ;;
    --threads) threads=${args[i+1]} ;;
    *.fits) [[ -z $image ]] && image=${args[i]} ;;
  esac
done
[[ " $* " == *" measure "* && " $* " == *" --local "* ]] || { echo "fake: unexpected call: $*" >&2; exit 2; }
echo "measure $image $out $threads" >> "$FAKE_LOG"
[[ $image == *bad* ]] && exit 3
echo catalogue > "$out"
"""


class Sharding(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="anacal-shard-")
        self.cli = os.path.join(self.tmp, "anacal-cli")
        with open(self.cli, "w") as f:
            f.write(FAKE_CLI)
        os.chmod(self.cli, 0o755)
        self.log = os.path.join(self.tmp, "calls.log")
        self.images = [f"/data/field_{i:04d}.fits" for i in range(11)]
        self.list = os.path.join(self.tmp, "files.txt")
        with open(self.list, "w") as f:
            f.write("# campaign\n\n" + "\n".join(self.images[:5]) + "\n  \n" + "\n".join(self.images[5:]) + "\n")
        self.out = os.path.join(self.tmp, "out")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def calls(self):
        if not os.path.exists(self.log):
            return []
        with open(self.log) as f:
            return [line.split() for line in f]

    def run_array(self, task, count, extra_env=None):
        env = dict(os.environ, SLURM_ARRAY_TASK_ID=str(task), SLURM_ARRAY_TASK_COUNT=str(count),
                   SLURM_CPUS_PER_TASK="3", ANACAL_CLI=self.cli, FAKE_LOG=self.log, **(extra_env or {}))
        env.pop("SLURM_ARRAY_TASK_MIN", None) if not extra_env or "SLURM_ARRAY_TASK_MIN" not in extra_env else None
        return subprocess.run(["bash", os.path.join(DEPLOY, "slurm", "measure-array.sh"), self.list, self.out],
                              capture_output=True, text=True, env=env, timeout=60)

    def check_partition(self, shards):
        flat = [img for s in shards for img in s]
        self.assertEqual(len(flat), len(set(flat)), "shards overlap")
        self.assertEqual(sorted(flat), sorted(self.images), "shards do not cover the list")

    def test_array_shards_are_disjoint_and_cover_the_list(self):
        for count in (1, 3, 4, 11, 16):
            shutil.rmtree(self.out, ignore_errors=True)
            if os.path.exists(self.log):
                os.unlink(self.log)
            shards = []
            for task in range(count):
                before = len(self.calls())
                r = self.run_array(task, count)
                self.assertEqual(r.returncode, 0, r.stderr)
                shards.append([c[1] for c in self.calls()[before:]])
            self.check_partition(shards)
            for c in self.calls():
                self.assertEqual(c[2], os.path.join(self.out, os.path.basename(c[1])[:-5] + "_anacal.fits"))
                self.assertEqual(c[3], "3")  # threads = SLURM_CPUS_PER_TASK

    def test_existing_outputs_are_skipped(self):
        self.assertEqual(self.run_array(0, 2).returncode, 0)
        first = len(self.calls())
        r = self.run_array(0, 2)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(len(self.calls()), first, "a second run measured again")
        self.assertIn("skip", r.stdout)

    def test_array_starting_at_another_index(self):
        shards = []
        for task in (5, 6, 7):
            before = len(self.calls())
            r = self.run_array(task, 3, {"SLURM_ARRAY_TASK_MIN": "5"})
            self.assertEqual(r.returncode, 0, r.stderr)
            shards.append([c[1] for c in self.calls()[before:]])
        self.check_partition(shards)

    def test_failures_are_reported_and_the_rest_still_runs(self):
        with open(self.list, "a") as f:
            f.write("/data/bad_one.fits\n")
        self.images.append("/data/bad_one.fits")
        results = [self.run_array(t, 2) for t in range(2)]
        self.assertEqual(sorted(r.returncode for r in results), [0, 1])
        self.assertEqual(sorted(c[1] for c in self.calls()), sorted(self.images))
        self.assertIn("bad_one.fits", "".join(r.stderr for r in results))

    def test_outside_the_array_is_a_usage_error(self):
        self.assertEqual(self.run_array(4, 4).returncode, 2)
        env = dict(os.environ, ANACAL_CLI=self.cli)
        env.pop("SLURM_ARRAY_TASK_ID", None)
        r = subprocess.run(["bash", os.path.join(DEPLOY, "slurm", "measure-array.sh"), self.list, self.out],
                           capture_output=True, text=True, env=env)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("SLURM_ARRAY_TASK_ID", r.stderr)

    def test_indexed_job_script_shards_the_same_way(self):
        job = manifests()["Job"][0]
        c = job["spec"]["template"]["spec"]["containers"][0]
        count = int({e["name"]: e["value"] for e in c["env"]}["SHARD_COUNT"])
        os.makedirs(self.out)
        script = (c["args"][0].replace("/etc/anacal/files.txt", self.list).replace("/results", self.out)
                  .replace("/opt/anacal/bin/anacal-cli", self.cli))
        shards = []
        for index in range(count):
            before = len(self.calls())
            env = dict(os.environ, JOB_COMPLETION_INDEX=str(index), SHARD_COUNT=str(count), FAKE_LOG=self.log)
            r = subprocess.run(["bash", "-c", script], capture_output=True, text=True, env=env, timeout=60)
            self.assertEqual(r.returncode, 0, r.stderr)
            shards.append([x[1] for x in self.calls()[before:]])
        self.check_partition(shards)
        env = dict(os.environ, JOB_COMPLETION_INDEX="0", SHARD_COUNT=str(count), FAKE_LOG=self.log)
        before = len(self.calls())
        subprocess.run(["bash", "-c", script], capture_output=True, text=True, env=env, timeout=60, check=True)
        self.assertEqual(len(self.calls()), before, "a retried pod measured again")


class Dockerfile(unittest.TestCase):
    def test_stages_user_and_healthcheck(self):
        text = read("Dockerfile")
        stages = list(dockerfile_stages())
        self.assertEqual(stages, ["build", "anacald", "anacal"])
        self.assertRegex(text, r"(?m)^FROM debian:bookworm AS build$")
        self.assertRegex(text, r"(?m)^FROM debian:bookworm-slim AS anacald$")
        self.assertRegex(text, r"(?m)^FROM anacald AS anacal$")
        self.assertIn("ENV PYTHONPATH=/opt/anacal/python", text)
        self.assertRegex(text, r"(?m)^USER anacal$")
        self.assertIn("--uid 10001", text)
        hc = re.search(r"HEALTHCHECK[^\n]*\\\n\s*CMD (\[.*\])", text)
        self.assertTrue(hc, "no HEALTHCHECK CMD")
        self.assertEqual(json.loads(hc.group(1)), ["/opt/anacal/bin/anacal-cli", "--server", "127.0.0.1:50051", "health"])

    def test_build_packages_match_setup_debian(self):
        build = set(dockerfile_stages()["build"])
        setup = setup_debian_packages()
        self.assertEqual(setup - build, TEST_ONLY, "setup-debian.sh packages missing from the build stage")
        self.assertFalse(build - setup - BUILD_EXTRAS, f"build-stage packages not in setup-debian.sh: {build - setup}")

    def test_runtime_packages_exist_and_cover_the_linked_libraries(self):
        runtime = set(dockerfile_stages()["anacald"])
        python = set(dockerfile_stages()["anacal"])
        self.assertLessEqual({"python3", "python3-numpy", "python3-astropy", "python3-grpcio", "python3-protobuf"}, python)
        status = subprocess.run(["dpkg-query", "-W", "-f=${Package} ${Status}\n", *sorted(python)],
                                capture_output=True, text=True)
        self.assertEqual({l.split()[0] for l in status.stdout.splitlines() if "install ok installed" in l}, python)
        status = subprocess.run(["dpkg-query", "-W", "-f=${Package} ${Status}\n", *sorted(runtime)],
                                capture_output=True, text=True)
        installed = {l.split()[0] for l in status.stdout.splitlines() if "install ok installed" in l}
        self.assertEqual(installed, runtime, "runtime packages unknown on this bookworm system")
        closure = dependency_closure(runtime | SLIM_BASE)
        binaries = [b for b in (ANACAL_CLI, ANACALD) if b and os.access(b, os.X_OK)]
        if not binaries:
            self.skipTest("no built binary to run ldd on")
        for binary in binaries:
            missing = {}
            linked = linked_packages(binary)
            if any(lib.startswith(("libasan.", "libubsan.", "libtsan.")) for lib in linked):
                self.skipTest("a sanitizer build (scripts/sanitize.sh): its binaries are not the image's")
            for lib, pkg in linked.items():
                if pkg not in closure:
                    missing[lib] = pkg
            self.assertFalse(missing, f"{os.path.basename(binary)} links libraries the runtime stage lacks: {missing}")

    def test_binaries_are_installed_where_the_image_runs_them(self):
        text = read("Dockerfile")
        self.assertIn("cmake --install build", text)
        self.assertIn("-DCMAKE_INSTALL_PREFIX=/opt/anacal", text)
        rules = ""
        for root, dirs, names in os.walk(SOURCE):
            dirs[:] = [d for d in dirs if not d.startswith(("build", "."))]
            if "CMakeLists.txt" in names:
                with open(os.path.join(root, "CMakeLists.txt")) as f:
                    rules += f.read()
        text += read("entrypoint.sh").replace("$prefix", "/opt/anacal").replace('$program', "anacal-cli")
        for name in ("anacald", "anacal-cli"):
            self.assertIn(f"/opt/anacal/bin/{name}", text)
            if name == "anacald" and not ANACALD:
                continue  # the daemon's CMake rules are not there yet
            self.assertRegex(rules, r"install\(TARGETS " + re.escape(name) + r" RUNTIME DESTINATION bin\)",
                             f"{name} has no install rule to bin/")

def dependency_closure(packages):
    """The packages plus everything they depend on (one dpkg-query over all installed packages)."""
    out = subprocess.run(["dpkg-query", "-W", "-f=${Package}\t${Depends},${Pre-Depends},${Provides}\n"],
                         capture_output=True, text=True, check=True).stdout
    deps = {}
    for line in out.splitlines():
        name, _, rest = line.partition("\t")
        names = [d.strip().split(" ")[0].split(":")[0] for alt in rest.split(",") for d in alt.split("|")]
        deps[name] = [n for n in names if n]
    seen, todo = set(), list(packages)
    while todo:
        p = todo.pop()
        if p not in seen:
            seen.add(p)
            todo.extend(deps.get(p, []))
    return seen


def linked_packages(binary):
    """{library: owning Debian package} for every library ldd resolves (one dpkg -S call)."""
    out = subprocess.run(["ldd", binary], capture_output=True, text=True, check=True).stdout
    paths = dict(re.findall(r"(?m)^\s*(\S+) => (/\S+)", out))
    candidates = set()
    for path in paths.values():
        candidates |= {path, os.path.realpath(path), "/usr" + path if path.startswith("/lib") else path}
    q = subprocess.run(["dpkg", "-S", *sorted(candidates)], capture_output=True, text=True).stdout
    owner = {}
    for line in q.splitlines():
        pkg, _, path = line.partition(": ")
        owner[path.strip()] = pkg.split(":")[0].split(",")[0]
    libs = {}
    for lib, path in paths.items():
        real = os.path.realpath(path)
        libs[lib] = owner.get(path) or owner.get(real) or owner.get("/usr" + path) or "?"
    return libs


class Flags(unittest.TestCase):
    def test_anacald_flags_are_the_contract_s(self):
        for where, args in daemon_invocations().items():
            flags = {a.split("=")[0] for a in args if a.startswith("--")}
            self.assertTrue(flags, where)
            self.assertFalse(flags - CONTRACT_FLAGS, f"{where}: flags not in the daemon contract: {flags - CONTRACT_FLAGS}")

    def test_anacald_flags_exist_in_the_binary(self):
        if not ANACALD:
            self.skipTest("ANACALD is not set: the anacald target does not exist yet")
        help_text = subprocess.run([ANACALD, "--help"], capture_output=True, text=True, timeout=30).stdout
        for where, args in daemon_invocations().items():
            for flag in {a.split("=")[0] for a in args if a.startswith("--")}:
                self.assertIn(flag, help_text, f"{where}: anacald --help has no {flag}")

    def test_anacal_cli_options_exist(self):
        self.assertTrue(os.access(ANACAL_CLI, os.X_OK), f"ANACAL_CLI={ANACAL_CLI!r} is not built")
        measure = subprocess.run([ANACAL_CLI, "measure", "--help"], capture_output=True, text=True).stdout
        for opt in ("--local", "-o,--output", "--threads"):
            self.assertIn(opt, measure)
        top = subprocess.run([ANACAL_CLI, "--help"], capture_output=True, text=True).stdout
        self.assertIn("-q,--quiet", top)
        if "--server" not in top or not re.search(r"(?m)^\s+health\s", top):
            self.skipTest("anacal-cli has no --server/health yet (being added): probe commands not checked")
        health = subprocess.run([ANACAL_CLI, "health", "--help"], capture_output=True, text=True)
        self.assertEqual(health.returncode, 0, health.stderr)


class RealDaemonLoadsTheConfigs(unittest.TestCase):
    def run_config(self, cfg):
        from anacal_client import Client
        from anacal_client.daemon import Daemon

        with tempfile.TemporaryDirectory() as tmp:
            # Keep every key; point the paths and the listener at the test's sandbox.
            cfg = dict(cfg, listen=["127.0.0.1:0"], allowed_roots=[tmp], spool_dir=os.path.join(tmp, "spool"),
                       results_dir=os.path.join(tmp, "results"))
            cfg.pop("allow_insecure_remote", None)
            path = os.path.join(tmp, "anacald.yaml")
            with open(path, "w") as f:
                yaml.safe_dump(cfg, f)
            d = Daemon(ANACALD, args=["--config", path], listen="127.0.0.1:0")
            # The flag --listen given by Daemon replaces the YAML list (flags win).
            d.start()
            try:
                with Client(d.target, timeout=30) as c:
                    self.assertEqual(c.health(), "SERVING")
                self.assertEqual(d.stop(timeout=90), 0, d.log())
            finally:
                d.kill()
                d.cleanup()

    def test_example_configs(self):
        if not ANACALD:
            self.skipTest("ANACALD is not set: the anacald target does not exist yet")
        self.run_config(yaml_docs("anacald.yaml")[0])
        self.run_config(yaml.safe_load(manifests()["ConfigMap"][0]["data"]["anacald.yaml"]))


if __name__ == "__main__":
    result = unittest.main(exit=False, verbosity=2).result
    if not result.wasSuccessful():
        sys.exit(1)
    sys.exit(77 if result.testsRun and len(result.skipped) == result.testsRun else 0)
