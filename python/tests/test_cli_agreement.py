"""Python results equal the CSV files the `ossicle` program writes for the same command."""
import os
import unittest

import numpy as np

import ossicle
from support import SOURCE_DIR, assert_close, read_csv, run_cli


class CliAgreement(unittest.TestCase):
    def check_table(self, table, csv, what):
        self.assertEqual(list(table.keys()), list(csv.keys()), what)
        self.assertGreater(len(next(iter(csv.values()))), 0, what)
        for name, column in csv.items():
            assert_close(self, table[name], column, what="%s column %s" % (what, name))

    def test_modes_equal_cli_csv(self):
        code, err, out = run_cli("modes", "model_2", "kj=1000", "Ad=55")
        self.assertEqual(code, 0, err)
        r = ossicle.open("model_2", kj=1000, Ad=55).modes()
        self.check_table(r["table"], read_csv(out, ".modes.csv"), "undamped modes")
        self.check_table(r["damped_table"], read_csv(out, ".modes.damped.csv"), "damped modes")
        assert_close(self, r["f_hz"], read_csv(out, ".modes.csv")["f"], what="f_hz array")

    def test_model_file_modes_equal_cli_csv(self):
        # a user's model file, generated, compiled and cached as the CLI does
        path = os.path.join(SOURCE_DIR, "tests", "models", "cart_pendulum.toml")
        code, err, out = run_cli("modes", path)
        self.assertEqual(code, 0, err)
        m = ossicle.open(path)
        self.assertEqual(m.info["kind"], "user")
        self.check_table(m.modes()["table"], read_csv(out, ".modes.csv"), "model file modes")

    def test_freq_equals_cli_csv(self):
        code, err, out = run_cli("freq", "model_2", "--from", "100", "--to", "10000", "--points", "50")
        self.assertEqual(code, 0, err)
        csv = read_csv(out, ".freq.csv")
        f = ossicle.frequency_grid(100, 10000, 50)
        assert_close(self, f, csv["f"], what="grid")
        r = ossicle.open("model_2").frequency_response(f)
        self.check_table(r["table"], csv, "frequency response")
        k = r["outputs"].index("footplate_velocity")
        assert_close(self, np.abs(r["H"][k]), csv["footplate_velocity_mag"], what="|H| footplate")
        assert_close(self, np.angle(r["H"][k], deg=True), csv["footplate_velocity_phase"], what="phase")

    def test_published_freq_equals_cli_csv(self):
        code, err, out = run_cli("freq", "published:model_2", "--points", "20", "--method", "direct")
        self.assertEqual(code, 0, err)
        r = ossicle.open("published:model_2").frequency_response(ossicle.frequency_grid(100, 10000, 20),
                                                                 method="direct")
        self.check_table(r["table"], read_csv(out, ".freq.csv"), "published frequency response")

    def test_sim_equals_cli_csv(self):
        code, err, out = run_cli("sim", "model_2", "--tone", "1000Hz@100dB", "--for", "5ms", "--dt", "0.01ms")
        self.assertEqual(code, 0, err)
        m = ossicle.open("model_2")
        r = m.simulate(ossicle.Tone(1000, spl_db=100), duration_ms=5, dt_ms=0.01, method="dopri5")
        csv = read_csv(out, ".sim.csv")
        self.check_table(r["table"], csv, "transient")
        assert_close(self, r["q"][:, 0], csv[m.coordinates[0]], what="q array")
        assert_close(self, r["u"][:, 0], csv[m.speeds[0]], what="u array")


if __name__ == "__main__":
    unittest.main()
