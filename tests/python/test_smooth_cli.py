"""The smoother binding on a 120 s run against `rins smooth --duration-s 120`.

The CLI writes the smoothed calibration at the last epoch to calibration.yaml (each value the
shortest decimal that gives the SI value back in its unit: compared to 1e-12 after reading back
through the scenario loader) and each iteration's correction to smoother.csv (full precision).
It writes no sigma at full precision: the sigma of the binding is checked against the same
smoother fed the simulated log as arrays, and for being positive where it is computed."""

import os
import unittest

import numpy as np

import rins
from rins_test_support import (DEFAULT_SCENARIO, assert_parameters_close, out_dir, read_cli_calibration, read_csv,
                               run_cli)

RTOL = 1e-12
DURATION_S = 120.0


class SmoothAgainstCliTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = out_dir("smooth")
        run_cli("smooth", "--config", DEFAULT_SCENARIO, "--duration-s", str(DURATION_S), "--method", "batch", "--out", cls.dir)
        cls.scenario = rins.load_scenario(DEFAULT_SCENARIO)
        cls.scenario.duration_s = DURATION_S
        cls.result = rins.smooth(cls.scenario, method="batch")

    def test_calibration_matches_calibration_yaml(self):
        self.assertEqual(self.result["t_end"], DURATION_S)
        assert_parameters_close(self, self.result["calibration"], read_cli_calibration(self.dir), RTOL)

    def test_iterations_match_smoother_csv(self):
        cli = read_csv(os.path.join(self.dir, "smoother.csv"))
        self.assertEqual(self.result["iterations"], len(cli["iteration"]))
        np.testing.assert_allclose(self.result["correction_norms"], cli["correction"], rtol=RTOL, atol=0)

    def test_log_arrays_give_the_same_smoothing(self):
        log = rins.Simulator(self.scenario).simulate()
        r = rins.smooth(self.scenario, log["t"], log["dtheta"], log["dvel"], log["enc"], method="batch")
        np.testing.assert_array_equal(r["residual"], self.result["residual"])
        np.testing.assert_array_equal(r["sigma"], self.result["sigma"])
        np.testing.assert_array_equal(r["cal_covariance"], self.result["cal_covariance"])
        self.assertEqual(r["samples"], self.result["samples"])
        sigma_cal = self.result["sigma"][9:]
        self.assertTrue(np.all(sigma_cal > 0))
        np.testing.assert_allclose(np.sqrt(np.diag(self.result["cal_covariance"])), sigma_cal, rtol=1e-15)

    def test_rts(self):
        r = rins.smooth(self.scenario, method="rts", iterations=1)
        self.assertEqual(r["iterations"], 1)
        self.assertEqual(r["sigma"].shape, (21,))
        self.assertTrue(np.all(r["sigma"] > 0))


if __name__ == "__main__":
    unittest.main()
