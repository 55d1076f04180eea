"""Bad input raises ValueError with the very message the CLI prints."""
import os
import unittest

import ossicle
from support import SOURCE_DIR, cli_error


class Errors(unittest.TestCase):
    def test_non_physical_parameters_message_of_cli(self):
        expected = cli_error("modes", "model_2", "m1=-1")
        self.assertIn("not physical", expected)
        m = ossicle.open("model_2")
        with self.assertRaises(ValueError) as e:
            m.with_parameters(m1=-1)
        self.assertEqual(str(e.exception), expected)
        with self.assertRaises(ValueError) as e:
            ossicle.open("model_2", m1=-1)
        self.assertEqual(str(e.exception), expected)

    def test_unknown_parameter_message_of_cli(self):
        expected = cli_error("modes", "model_2", "nosuch=1")
        with self.assertRaises(ValueError) as e:
            ossicle.open("model_2").with_parameters(nosuch=1)
        self.assertEqual(str(e.exception), expected)

    def test_bad_model_file_names_file_and_line(self):
        path = os.path.join(SOURCE_DIR, "tests", "bad_models", "unknown_key.toml")
        expected = cli_error("modes", path)
        self.assertIn("unknown_key.toml:", expected)
        with self.assertRaises(ValueError) as e:
            ossicle.open(path)
        self.assertEqual(str(e.exception), expected)
        self.assertRegex(str(e.exception), r"unknown_key\.toml:\d+")

    def test_unknown_model_message_of_cli(self):
        expected = cli_error("modes", "no_such_model")
        with self.assertRaises(ValueError) as e:
            ossicle.open("no_such_model")
        self.assertEqual(str(e.exception), expected)

    def test_bad_input_message_of_cli(self):
        expected = cli_error("sim", "model_2", "--tone", "-5Hz@100dB", "--for", "1ms")
        with self.assertRaises(ValueError) as e:
            ossicle.Tone(-5, spl_db=100)
        self.assertEqual(str(e.exception), expected)

    def test_bad_transient_options_message_of_cli(self):
        expected = cli_error("sim", "model_2", "--for", "1ms", "--rtol", "1e-30")
        with self.assertRaises(ValueError) as e:
            ossicle.open("model_2").simulate(duration_ms=1, rtol=1e-30)
        self.assertEqual(str(e.exception), expected)


if __name__ == "__main__":
    unittest.main()
