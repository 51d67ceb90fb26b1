"""anacal_client's in-process analysis (shear, profile, fit_profile, fit_catalog, covariance):
the numbers are exactly those of the same `anacal-cli` command, the results are typed (dataclasses,
a Table with units), a catalogue given as an astropy Table gives what its file gives, the
server's fit and the local one share one schema, and errors are Python's, naming keyword
arguments. Needs no server.

Run by CTest with /usr/bin/python3, ANACAL_CLI and PYTHONPATH=<build>/python.
"""
import json
import os
import subprocess
import tempfile
import unittest

import astropy.units as u
import numpy as np
from astropy.table import Table

import anacal_client as ac

CLI = os.environ["ANACAL_CLI"]
REF = os.path.join(os.environ["ANACAL_REFERENCE_DIR"], "fpfs", "isolated_exp")


def cli(*args):
    return subprocess.run([CLI, "-q", *args], check=True, capture_output=True, text=True).stdout


class Analysis(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.cat = os.path.join(cls.tmp.name, "cat.fits")
        cli("measure", os.path.join(REF, "image.fits"), "--local", "--psf", os.path.join(REF, "psf.fits"),
            "--noise-image", os.path.join(REF, "noise.fits"), "--threads", "1", "-o", cls.cat)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_shear_is_the_cli_s_and_a_table_gives_the_same(self):
        ref = json.loads(cli("shear", self.cat, "--format", "json"))
        g = ac.shear(self.cat)
        self.assertIsInstance(g, ac.ShearResult)
        self.assertEqual((g.g1, g.g1_err, g.g2, g.g2_err, g.rows), (ref["g1"], ref["g1_err"], ref["g2"],
                                                                   ref["g2_err"], ref["rows"]))
        self.assertTrue(g.usable)
        self.assertEqual(g.extra["sum_r11"], ref["sum_r11"])
        from_table = ac.shear(Table.read(self.cat, hdu="CATALOG"))
        self.assertEqual((from_table.g1, from_table.g2), (g.g1, g.g2))

    def test_profile_is_a_table_with_units_and_the_cli_s_numbers(self):
        out = os.path.join(self.tmp.name, "p.csv")
        cli("profile", self.cat, "--center", "511.5,511.5", "--bins", "linear:10:90:4", "-o", out, "--overwrite")
        p = ac.profile([self.cat], center=(511.5, 511.5), bins="linear:10:90:4")
        self.assertEqual(len(p), 4)
        self.assertEqual(p["theta_lo"].unit, u.arcsec)
        self.assertEqual(list(p["theta_lo"].quantity.to_value(u.arcsec)), [10, 30, 50, 70])
        ref = ac.analysis._read_profile_csv(out)
        for name in ("g_t", "g_t_err", "g_x", "n_sources"):
            np.testing.assert_array_equal(p[name], ref[name], err_msg=name)
        self.assertEqual(p.meta["bins"], "linear:10:90:4")
        # A list of edges is the same binning.
        q = ac.profile(self.cat, center=(511.5, 511.5), bins=[10, 30, 50, 70, 90])
        np.testing.assert_array_equal(q["g_t"], p["g_t"])

    def test_fit_profile_is_the_cli_s_json_as_a_fit_result(self):
        p = ac.profile(self.cat, center=(511.5, 511.5), bins="linear:10:90:4")
        fit = ac.fit_profile(p, z_lens=0.25, z_source=1.0, concentration="fixed:4", steps=200, burn=100, threads=1)
        self.assertIsInstance(fit, ac.FitResult)
        self.assertIsInstance(fit.log10_mass, ac.Parameter)
        self.assertIsInstance(fit.usable, bool)
        self.assertEqual(fit.walkers, 32)
        self.assertEqual(fit.steps, 200)
        self.assertFalse(fit.concentration.free if fit.concentration else False)
        path = os.path.join(self.tmp.name, "fit_in.csv")
        ac.analysis._write_profile(p, path)
        ref = json.loads(cli("fit", "profile", "--local", "--profile", path, "--z-lens", "0.25", "--z-source", "1.0",
                             "--concentration", "fixed:4", "--steps", "200", "--burn", "100", "--threads", "1",
                             "--format", "json"))
        got = fit.to_dict()
        for d in (ref, got):  # the timing, and the input file's (temporary) name
            d.pop("seconds", None)
            d.pop("profile", None)
        self.assertEqual(got, ref)
        self.assertEqual(fit["log10_mass"]["median"], fit.log10_mass.median)
        self.assertIsNone(fit.chain)
        # chains=True: the kept MCMC samples, walkers x (steps - burn) rows, c fixed -> no c column.
        withc = ac.fit_profile(p, z_lens=0.25, z_source=1.0, concentration="fixed:4", steps=200, burn=100, threads=1,
                               chains=True)
        self.assertEqual(len(withc.chain), 32 * 100)
        self.assertEqual(set(withc.chain.colnames), {"step", "walker", "log10_mass", "log_prob"})
        self.assertEqual(withc.log10_mass.median, fit.log10_mass.median)  # the same chain
        self.assertAlmostEqual(float(np.median(withc.chain["log10_mass"])), fit.log10_mass.median, places=9)
        self.assertAlmostEqual(fit.m200c_msun, 10 ** fit.log10_mass.median)

    def test_fit_catalog_and_covariance(self):
        fit = ac.fit_catalog(self.cat, center=(511.5, 511.5), z_lens=0.25, z_source=1.0, bins="linear:10:90:4",
                             errors="shape", steps=100, burn=50, concentration="fixed:4", threads=1)
        self.assertIsInstance(fit, ac.FitResult)
        self.assertIn("log10_mass", fit)
        cov = ac.covariance((120, 200), bins="linear:15:495:3")
        self.assertEqual(cov.matrix.shape, (3, 3))
        np.testing.assert_allclose(cov.matrix, cov.matrix.T, rtol=0, atol=0)
        np.testing.assert_allclose(np.sqrt(np.diag(cov.matrix)), cov.sigma, rtol=1e-12)
        self.assertEqual(list(cov.theta_edges_arcsec), [15, 175, 335, 495])
        self.assertGreater(cov.n_clusters, 0)
        self.assertIn("shot_x_shape", cov.terms)

    def test_errors_are_python_s(self):
        with self.assertRaisesRegex(ValueError, r"center=\(x, y\)"):
            ac.profile(self.cat, bins="linear:10:90:4")
        with self.assertRaises(ac.AnacalCommandError) as ctx:
            ac.profile(self.cat, center=(511.5, 511.5), bins="linear:90:10:4")
        self.assertEqual(ctx.exception.exit_code, 3)
        self.assertIn("bins 'linear:90:10:4'", str(ctx.exception))
        self.assertNotIn("--", str(ctx.exception))
        # A CLI flag in a message is given its keyword name.
        self.assertEqual(ac.analysis._pythonic("give --pixel-scale or PIXSCALE", {"--pixel-scale": "pixel_scale"}),
                         "give pixel_scale= or PIXSCALE")
        with self.assertRaises(FileNotFoundError):
            ac.shear(os.path.join(self.tmp.name, "missing.fits"))
        with self.assertRaisesRegex(TypeError, "expected a path or an astropy Table"):
            ac.shear([42])
        old = os.environ["ANACAL_CLI"]
        os.environ["ANACAL_CLI"] = "/nonexistent/anacal-cli"
        try:
            with self.assertRaisesRegex(FileNotFoundError, "needs the anacal-cli program"):
                ac.shear(self.cat)
        finally:
            os.environ["ANACAL_CLI"] = old


if __name__ == "__main__":
    unittest.main()
