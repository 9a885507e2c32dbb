"""The default scenario (1 h at 20 Hz) through the bindings — simulate, push every sample into
the filter — against `rins calibrate --no-smooth --no-fit`.

What the CLI writes at full precision: states.csv, whose last row is the filter at the last
sample (numbers as the shortest text that reads back exactly): the estimated calibration states
relative to the prior and the sigma of all 21 states. calibration.yaml holds the compensated
values in the scenario's units (deg/h, ug, arcsec, mm), each the shortest decimal that gives the
SI value back, so it is read back through the scenario loader and compared to 1e-12 as well."""

import os
import unittest

import numpy as np

import rins
from rins_test_support import (DEFAULT_SCENARIO, assert_parameters_close, out_dir, read_cli_calibration, read_csv,
                               run_cli)

RTOL = 1e-12


class CalibrateAgainstCliTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = out_dir("calibrate")
        run_cli("calibrate", "--config", DEFAULT_SCENARIO, "--no-smooth", "--no-fit", "--out", cls.dir)
        cls.scenario = rins.load_scenario(DEFAULT_SCENARIO)
        log = rins.Simulator(cls.scenario).simulate()
        cls.filter = rins.CalibrationFilter(cls.scenario, rins.ImuSample.from_log(log, 0))
        cls.filter.push(log["t"][1:], log["dtheta"][1:], log["dvel"][1:], log["enc"][1:])
        cls.estimate = cls.filter.estimate()
        cls.states = read_csv(os.path.join(cls.dir, "states.csv"))

    def test_samples_and_time(self):
        self.assertEqual(self.filter.stats()["samples"], 72000)
        self.assertEqual(self.estimate["t"], self.states["t"][-1])

    def test_calibration_states_match_states_csv(self):
        cli = np.array([self.states[name][-1] for name in rins.calibration_state_names])
        np.testing.assert_allclose(self.estimate["residual"], cli, rtol=RTOL, atol=0)

    def test_sigma_matches_states_csv(self):
        cli = np.array([self.states[name + "_sigma"][-1] for name in rins.state_names])
        np.testing.assert_allclose(self.estimate["sigma"], cli, rtol=RTOL, atol=0)

    def test_calibration_matches_calibration_yaml(self):
        assert_parameters_close(self, self.estimate["calibration"], read_cli_calibration(self.dir), RTOL)


if __name__ == "__main__":
    unittest.main()
