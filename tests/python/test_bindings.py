"""Quick tests of the Python module: the API, shapes, units of the keys, errors."""

import copy
import os
import unittest

import numpy as np

import rins
from rins_test_support import DEFAULT_SCENARIO, out_dir


def short_scenario(duration_s=30.0):
    s = rins.load_scenario(DEFAULT_SCENARIO)
    s.duration_s = duration_s
    return s


class ScenarioTest(unittest.TestCase):
    def test_version(self):
        self.assertRegex(rins.__version__, r"^\d+\.\d+\.\d+$")

    def test_load_fields_and_yaml_round_trip(self):
        s = rins.load_scenario(DEFAULT_SCENARIO)
        self.assertEqual(s.name, "zhang2015")
        self.assertEqual(s.duration_s, 3600.0)
        self.assertEqual(s.rate_hz, 20.0)
        self.assertEqual(s.seed, 1)
        self.assertEqual(s.source_path, DEFAULT_SCENARIO)
        s.seed = 7
        s.duration_s = 60.0
        s.name = "edited"
        back = rins.parse_scenario(s.to_yaml(), "edited")
        self.assertEqual((back.name, back.seed, back.duration_s), ("edited", 7, 60.0))
        self.assertAlmostEqual(back.site["lat_rad"], np.radians(39.98), places=15)
        self.assertEqual(back.prior["lever_arm"].shape, (3, 3))

    def test_copy_is_independent(self):
        s = rins.load_scenario(DEFAULT_SCENARIO)
        c = copy.copy(s)
        c.seed = 99
        self.assertEqual(s.seed, 1)

    def test_bad_path_names_the_file(self):
        path = os.path.join(out_dir("bad_path"), "no_such_scenario.yaml")
        with self.assertRaises(ValueError) as e:
            rins.load_scenario(path)
        self.assertIn(path, str(e.exception))

    def test_bad_key_names_origin_and_key(self):
        text = rins.load_scenario(DEFAULT_SCENARIO).to_yaml().replace("rate_hz: 20", "rate_hz: -20", 1)
        with self.assertRaises(ValueError) as e:
            rins.parse_scenario(text, "my_text.yaml")
        self.assertIn("my_text.yaml", str(e.exception))
        self.assertIn("rate_hz", str(e.exception))

    def test_bad_setter(self):
        s = rins.Scenario()
        with self.assertRaises(ValueError):
            s.duration_s = -1.0


class SimulatorFilterTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scenario = short_scenario()
        cls.sim = rins.Simulator(cls.scenario)
        cls.log = cls.sim.simulate()

    def test_simulate_shapes(self):
        n = self.sim.num_samples + 1
        self.assertEqual(n, 601)
        shapes = {"t": (n,), "dtheta": (n, 3), "dvel": (n, 3), "enc": (n, 2), "q_s_n": (n, 4), "v_n": (n, 3),
                  "lat_rad": (n,), "lon_rad": (n,), "height_m": (n,), "gimbal": (n, 2), "gyro_bias": (n, 3),
                  "accel_bias": (n, 3)}
        for key, shape in shapes.items():
            self.assertEqual(self.log[key].shape, shape, key)
        np.testing.assert_allclose(np.diff(self.log["t"]), self.sim.dt, rtol=1e-9)
        self.assertEqual(self.log["t"][0], self.sim.initial_sample.t)
        np.testing.assert_array_equal(self.log["dtheta"][0], 0.0)
        np.testing.assert_allclose(np.linalg.norm(self.log["q_s_n"], axis=1), 1.0, rtol=1e-12)
        # the same run on every call
        np.testing.assert_array_equal(self.sim.simulate()["dvel"], self.log["dvel"])

    def make_filter(self):
        return rins.CalibrationFilter(self.scenario, rins.ImuSample.from_log(self.log))

    def test_filter_push_and_estimate(self):
        f = self.make_filter()
        log = self.log
        self.assertEqual(f.push(log["t"][1:], log["dtheta"][1:], log["dvel"][1:], log["enc"][1:]), 600)
        e = f.estimate()
        self.assertEqual(e["t"], log["t"][-1])
        self.assertEqual(e["state_names"], rins.state_names)
        self.assertEqual(len(rins.state_names), 21)
        self.assertEqual(e["sigma"].shape, (21,))
        self.assertEqual(e["residual"].shape, (12,))
        self.assertEqual(e["calibration"]["lever_arm"].shape, (3, 3))
        P = f.covariance()
        self.assertEqual(P.shape, (21, 21))
        np.testing.assert_allclose(np.sqrt(np.diag(P)), e["sigma"], rtol=1e-15)
        st = f.stats()
        self.assertEqual(st["samples"], 600)
        self.assertGreater(st["zupt_accepted"], 0)
        self.assertEqual(f.nav_state()["t"], log["t"][-1])

    def test_aligned_filter_continues_after_the_window(self):
        log = self.log
        rows = (log["t"][1:], log["dtheta"][1:], log["dvel"][1:], log["enc"][1:])
        f, a, used = rins.CalibrationFilter.aligned(self.scenario, rins.ImuSample.from_log(log), 20.0, *rows)
        self.assertEqual(a["t_end"], log["t"][used])  # the last row it took: rows[used - 1], log row `used`
        self.assertGreaterEqual(a["t_end"] - log["t"][0], 20.0)
        self.assertEqual(f.nav_state()["t"], a["t_end"])
        # the truth of the base attitude (the site's) within 3 sigma of the alignment
        site = self.scenario.site
        sd = a["angles_sigma_rad"]
        self.assertLessEqual(abs(a["pitch_rad"] - site["pitch_rad"]), 3 * sd[1])
        self.assertLessEqual(abs(a["roll_rad"] - site["roll_rad"]), 3 * sd[2])
        dh = (a["heading_rad"] - site["heading_rad"] + np.pi) % (2 * np.pi) - np.pi
        self.assertLessEqual(abs(dh), 3 * sd[0])
        self.assertEqual(f.push(*(r[used:] for r in rows)), len(rows[0]) - used)
        self.assertEqual(f.nav_state()["t"], log["t"][-1])
        with self.assertRaisesRegex(ValueError, "longer than the rows"):
            rins.CalibrationFilter.aligned(self.scenario, rins.ImuSample.from_log(log), 40.0, *rows)
        with self.assertRaisesRegex(ValueError, "window"):
            rins.CalibrationFilter.aligned(self.scenario, rins.ImuSample.from_log(log), 0.0, *rows)

    def test_push_in_pieces_is_push_at_once(self):
        f, g = self.make_filter(), self.make_filter()
        log = self.log
        f.push(log["t"][1:], log["dtheta"][1:], log["dvel"][1:], log["enc"][1:])
        for a, b in ((1, 200), (200, 201), (201, 601)):
            g.push(log["t"][a:b], log["dtheta"][a:b], log["dvel"][a:b], log["enc"][a:b])
        np.testing.assert_array_equal(f.covariance(), g.covariance())

    def test_host_calls_save_restore_and_model(self):
        log = self.log
        f, g = self.make_filter(), self.make_filter()
        f.push(log["t"][1:301], log["dtheta"][1:301], log["dvel"][1:301], log["enc"][1:301])
        snapshot = f.save()
        self.assertIsInstance(snapshot, bytes)
        g.restore(self.scenario, snapshot)
        for h in (f, g):
            h.set_stationary(False)
            h.push(log["t"][301:401], log["dtheta"][301:401], log["dvel"][301:401], log["enc"][301:401])
            self.assertEqual(h.update_velocity(np.zeros(3), np.full(3, 0.01)), "accepted")
            h.set_stationary(True)
            h.push(log["t"][401:], log["dtheta"][401:], log["dvel"][401:], log["enc"][401:])
        np.testing.assert_array_equal(f.covariance(), g.covariance())
        self.assertEqual(f.save(), g.save())
        st = f.stats()
        self.assertGreater(st["zupt_not_stationary"], 0)
        self.assertEqual(st["zupt_accepted"], g.stats()["zupt_accepted"])
        self.assertEqual(st["velocity_fix_accepted"], 1)
        m = f.model()
        self.assertIn(m["fit"], ("fits", "too early"))
        self.assertEqual(m["zupts"], st["zupt_accepted"] + st["zupt_rejected"])
        self.assertNotEqual(f.update_velocity(np.zeros(3), np.zeros(3)), "accepted")  # σ must be > 0
        with self.assertRaises(ValueError):
            g.restore(self.scenario, snapshot[:-1])

    def test_push_errors(self):
        f = self.make_filter()
        log = self.log
        with self.assertRaises(ValueError) as e:
            f.push(log["t"][1:5], log["dtheta"][1:4], log["dvel"][1:5], log["enc"][1:5])
        self.assertIn("dtheta", str(e.exception))
        # a time that does not increase: the rows before it are taken, the filter goes on
        t = log["t"][1:6].copy()
        t[3] = t[2]
        with self.assertRaises(ValueError) as e:
            f.push(t, log["dtheta"][1:6], log["dvel"][1:6], log["enc"][1:6])
        self.assertIn("row 3", str(e.exception))
        self.assertEqual(f.stats()["samples"], 3)
        f.push(log["t"][4:], log["dtheta"][4:], log["dvel"][4:], log["enc"][4:])
        self.assertEqual(f.stats()["samples"], 600)
        bad = log["dvel"][1:2].copy()
        bad[0, 0] = np.nan
        g = self.make_filter()
        with self.assertRaises(ValueError):
            g.push(log["t"][1:2], log["dtheta"][1:2], bad, log["enc"][1:2])

    def test_smooth_arguments(self):
        with self.assertRaises(ValueError):
            rins.smooth(self.scenario, method="nope")
        with self.assertRaises(ValueError):
            rins.smooth(self.scenario, self.log["t"])


if __name__ == "__main__":
    unittest.main()
