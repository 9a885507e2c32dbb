"""Shared helpers of the Python tests: where the CLI, the sources and the outputs are (from the
environment ctest sets), running the CLI, and reading back what it writes."""

import csv
import os
import subprocess
import tempfile

import numpy as np

import rins

SOURCE_DIR = os.environ.get("RINS_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
DEFAULT_SCENARIO = os.path.join(SOURCE_DIR, "config", "zhang2015.yaml")


def cli():
    """Path of the `rins` binary (RINS_CLI, set by ctest)."""
    path = os.environ.get("RINS_CLI")
    if not path or not os.access(path, os.X_OK):
        raise RuntimeError("set RINS_CLI to the rins binary (ctest does)")
    return path


def out_dir(name):
    """A fresh output directory under RINS_TEST_OUT (or a temporary one)."""
    base = os.environ.get("RINS_TEST_OUT")
    if base:
        os.makedirs(base, exist_ok=True)
    return tempfile.mkdtemp(prefix=name + "_", dir=base)


def run_cli(*args):
    """Runs `rins ARGS` in the source root; raises with its output when it fails."""
    done = subprocess.run([cli(), *args], cwd=SOURCE_DIR, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError("rins %s failed (%d):\n%s%s" % (" ".join(args), done.returncode, done.stdout, done.stderr))
    return done.stdout


def read_cli_calibration(directory):
    """The `prior:` section a CLI run wrote to DIRECTORY/calibration.yaml, read back in SI by the
    scenario loader: the run's resolved scenario with its prior section replaced by that file.
    The file holds the shortest decimal that reproduces each value in its unit, so this is the
    CLI's value to about one ulp."""
    with open(os.path.join(directory, "scenario.resolved.yaml")) as f:
        lines = f.read().splitlines()
    kept, skipping = [], False
    for line in lines:
        if line and not line[0].isspace() and not line.startswith("#"):
            skipping = line.startswith("prior:")
        if not skipping:
            kept.append(line)
    with open(os.path.join(directory, "calibration.yaml")) as f:
        text = "\n".join(kept) + "\n" + f.read()
    return rins.parse_scenario(text, os.path.join(directory, "calibration.yaml")).prior


def read_csv(path):
    """A CSV written by the CLI: dict of column name -> numpy array (full precision: shortest
    round-trip text)."""
    with open(path) as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    return {name: data[:, k] for k, name in enumerate(header)}


def assert_parameters_close(test, actual, expected, rtol):
    """Every entry of two calibration dicts agrees to rtol (relative, exact zeros included)."""
    test.assertEqual(sorted(actual), sorted(expected))
    for key in expected:
        np.testing.assert_allclose(actual[key], expected[key], rtol=rtol, atol=0, err_msg=key)
