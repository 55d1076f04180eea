"""A long simulate releases the GIL: another Python thread runs meanwhile."""
import threading
import time
import unittest

import ossicle


class Threads(unittest.TestCase):
    def test_second_thread_progresses_during_simulate(self):
        m = ossicle.open("model_2")
        ticks = []
        done = threading.Event()

        def count():
            while not done.is_set():
                ticks.append(time.monotonic())
                time.sleep(0.001)

        t = threading.Thread(target=count)
        t.start()
        time.sleep(0.01)
        start = time.monotonic()
        try:
            r = m.simulate(ossicle.Tone(1000, spl_db=100), duration_ms=500, dt_ms=0.01)
        finally:
            end = time.monotonic()
            done.set()
            t.join()
        self.assertGreater(end - start, 0.2, "the run was too short to tell")
        # With the GIL held the counter could not tick from the call's start until the
        # integration is over (most of the call); released, it ticks about once a millisecond.
        # The longest pause of the counter during the call tells the two apart.
        during = [start] + [x for x in ticks if start < x < end] + [end]
        longest = max(b - a for a, b in zip(during, during[1:]))
        self.assertLess(longest, 0.3 * (end - start), (longest, end - start, len(during)))
        self.assertEqual(len(r["t"]), 50001)


if __name__ == "__main__":
    unittest.main()
