"""Three anacald processes behind one round-robin channel (static ipv4 list, retry on
UNAVAILABLE): requests spread over all three; one process is killed (SIGKILL) mid-run and every
request still completes, on the two survivors, with catalogues identical to `anacal-cli measure
--local` (issue 6, item 6; docs/design/service.md §10.5).

Run by CTest with /usr/bin/python3; env: PYTHONPATH=<build>/python, ANACALD (unset while the
anacald target does not exist: then the file is skipped, exit 77), ANACAL_CLI.
"""
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import unittest
from concurrent import futures

import numpy as np
from astropy.table import Table

from anacal_client import Client
from anacal_client.daemon import Daemon

ANACALD = os.environ.get("ANACALD", "")
ANACAL_CLI = os.environ.get("ANACAL_CLI", "")
SKIP = None if ANACALD else "ANACALD is not set: the anacald target does not exist yet in this build"
PSF = {"model": "moffat", "fwhm": 0.8, "beta": 2.5}
N_IMAGES = 3
N_REQUESTS = 24
KILL_AFTER = 8


def run_cli(*args):
    out = subprocess.run([ANACAL_CLI, *args], capture_output=True, text=True, timeout=300)
    if out.returncode != 0:
        raise AssertionError(f"anacal-cli {' '.join(args)} -> {out.returncode}\n{out.stderr}")


@unittest.skipIf(SKIP, SKIP)
class RoundRobinPool(unittest.TestCase):
    def setUp(self):
        for name, path in (("ANACALD", ANACALD), ("ANACAL_CLI", ANACAL_CLI)):
            if not os.access(path, os.X_OK):
                raise AssertionError(f"{name}={path!r} is not built")
        self.tmp = tempfile.mkdtemp(prefix="anacal-multi-")
        self.images, self.local = [], []
        for i in range(N_IMAGES):
            image = os.path.join(self.tmp, f"sim{i}.fits")
            run_cli("simulate", "constant-shear", "--local", "--g", "0.02", "--size", "128", "--seed", str(10 + i),
                    "-o", image)
            out = os.path.join(self.tmp, f"sim{i}_local.fits")
            run_cli("-q", "measure", "--local", image, "--psf-fwhm", "0.8", "--psf-beta", "2.5", "-o", out)
            self.images.append(image)
            self.local.append(Table.read(out, hdu="CATALOG"))
        self.daemons = [Daemon(ANACALD, args=["--allowed-root", self.tmp, "--threads", "1"]).start()
                        for _ in range(3)]

    def tearDown(self):
        for d in self.daemons:
            d.kill()
            d.cleanup()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def served(self, daemon):
        with Client(daemon.target, timeout=30) as c:
            return int(c.info().get("requests_served", 0))

    def test_one_replica_killed_mid_run(self):
        target = "ipv4:" + ",".join(f"127.0.0.1:{d.port}" for d in self.daemons)
        client = Client(target, timeout=120, retries=5)
        self.assertTrue(client.multi_address)
        baseline = [self.served(d) for d in self.daemons]
        victim = self.daemons[1]
        done = []
        lock = threading.Lock()
        killed = threading.Event()
        served_by_victim = []

        def one(k):
            i = k % N_IMAGES
            table = client.measure(self.images[i], psf=PSF, server_path=True)
            with lock:
                done.append((k, i, table))
                if len(done) == KILL_AFTER and not killed.is_set():
                    served_by_victim.append(self.served(victim) - baseline[1])
                    victim.kill()  # SIGKILL: no drain, in-flight calls fail with UNAVAILABLE
                    killed.set()
            return k

        with futures.ThreadPoolExecutor(max_workers=3) as pool:
            finished = sorted(pool.map(one, range(N_REQUESTS)))
        client.close()

        self.assertEqual(finished, list(range(N_REQUESTS)))
        self.assertTrue(killed.is_set())
        self.assertIsNotNone(victim.proc.poll())
        for k, i, table in done:
            want = self.local[i]
            self.assertEqual(table.colnames, want.colnames)
            self.assertEqual(len(table), len(want), f"request {k}")
            for name in want.colnames:
                a, b = np.asarray(table[name]), np.asarray(want[name])
                self.assertTrue(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), f"request {k}: {name}")
        # Who served what: the request ids in each daemon's log (the daemon logs request ids);
        # without them, GetServerInfo's requests_served counters.
        ids = [table.meta["request_id"] for _, _, table in done]
        logs = [d.log() for d in self.daemons]
        by_log = [sum(1 for rid in ids if rid in text) for text in logs]
        if sum(by_log):
            self.assertGreater(by_log[1], 0, f"round robin never reached the second replica: {by_log}")
            self.assertTrue(by_log[0] > 0 and by_log[2] > 0, by_log)
            self.assertGreaterEqual(by_log[0] + by_log[2], N_REQUESTS - KILL_AFTER, by_log)
        else:
            self.assertGreater(served_by_victim[0], 0, "round robin never reached the second replica")
            survivors = [self.served(d) - b for d, b in zip(self.daemons, baseline) if d is not victim]
            self.assertTrue(all(s > 1 for s in survivors), survivors)

@unittest.skipIf(SKIP, SKIP)
class NodePoolOnUnixSockets(unittest.TestCase):
    """deploy/slurm/node_pool_driver.py feeding two unix-socket daemons (Slurm node-pool mode)."""

    def test_driver_measures_every_image_once(self):
        for name, path in (("ANACALD", ANACALD), ("ANACAL_CLI", ANACAL_CLI)):
            if not os.access(path, os.X_OK):
                raise AssertionError(f"{name}={path!r} is not built")
        tmp = tempfile.mkdtemp(prefix="anacal-pool-")
        daemons = []
        try:
            images = []
            for i in range(3):
                image = os.path.join(tmp, f"pool{i}.fits")
                run_cli("simulate", "constant-shear", "--local", "--g", "0.02", "--size", "128", "--seed",
                        str(20 + i), "-o", image)
                images.append(image)
            listing = os.path.join(tmp, "files.txt")
            with open(listing, "w") as f:
                f.write("\n".join(images) + "\n")
            out = os.path.join(tmp, "out")
            os.makedirs(out)
            for r in range(2):
                daemons.append(Daemon(ANACALD, listen=f"unix:{tmp}/anacald.{r}.sock",
                                      args=["--allowed-root", tmp, "--threads", "1"]).start())
            driver = os.path.join(os.path.dirname(__file__), "..", "..", "deploy", "slurm", "node_pool_driver.py")
            run = subprocess.run([sys.executable, driver, "--list", listing, "--out", out,
                                  *[d.listen for d in daemons]], capture_output=True, text=True, timeout=300)
            self.assertEqual(run.returncode, 0, run.stdout + run.stderr)
            for image in images:
                got = os.path.join(out, os.path.basename(image)[:-5] + "_anacal.fits")
                want = os.path.join(tmp, os.path.basename(image)[:-5] + "_local.fits")
                run_cli("-q", "measure", "--local", image, "-o", want)
                a, b = Table.read(got, hdu="CATALOG"), Table.read(want, hdu="CATALOG")
                self.assertEqual(a.colnames, b.colnames)
                for name in b.colnames:
                    x, y = np.asarray(a[name]), np.asarray(b[name])
                    self.assertTrue(np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), f"{image}: {name}")
            again = subprocess.run([sys.executable, driver, "--list", listing, "--out", out,
                                    *[d.listen for d in daemons]], capture_output=True, text=True, timeout=300)
            self.assertEqual(again.returncode, 0, again.stderr)
            self.assertEqual(again.stdout.count("skip "), len(images))
        finally:
            for d in daemons:
                d.kill()
                d.cleanup()
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    result = unittest.main(exit=False, verbosity=2).result
    if not result.wasSuccessful():
        sys.exit(1)
    sys.exit(77 if result.testsRun and len(result.skipped) == result.testsRun else 0)
