"""Kernels over a batch axis equal their per-state calls; with_parameters leaves the
original alone."""
import unittest

import numpy as np

import ossicle


class Kernels(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.m = ossicle.open("model_2")
        rng = np.random.default_rng(1)
        n = len(cls.m.coordinates)
        cls.q = 1e-3 * rng.standard_normal((7, n))
        cls.u = 1e-2 * rng.standard_normal((7, n))
        cls.inp = rng.standard_normal((7, len(cls.m.inputs)))
        cls.t = np.linspace(0, 1, 7)

    def test_names(self):
        self.assertEqual(self.m.name, "middle_ear_model_2")
        self.assertEqual(self.m.speeds, ["d" + c for c in self.m.coordinates])
        self.assertIn("p", self.m.inputs)
        p = self.m.parameters
        self.assertEqual(len(p["names"]), len(p["values"]))
        self.assertEqual(set(p["sources"]), {"default"})
        self.assertIn("middle_ear_model_2", ossicle.models())
        self.assertIn("published:model_2", ossicle.models())

    def test_batched_equal_single(self):
        m, q, u, inp, t = self.m, self.q, self.u, self.inp, self.t
        M, F = m.mass_matrix(q, t), m.forcing(t, q, u, inp)
        T, V, R = m.kinetic_energy(q, u), m.potential_energy(q), m.rayleigh_function(q, u)
        Q = m.applied_loads(t, q, u, inp)
        self.assertEqual(M.shape, (7, len(m.coordinates), len(m.coordinates)))
        for k in range(7):
            np.testing.assert_array_equal(M[k], m.mass_matrix(q[k], t[k]))
            np.testing.assert_array_equal(F[k], m.forcing(t[k], q[k], u[k], inp[k]))
            np.testing.assert_array_equal(Q[k], m.applied_loads(t[k], q[k], u[k], inp[k]))
            self.assertEqual(T[k], m.kinetic_energy(q[k], u[k]))
            self.assertEqual(V[k], m.potential_energy(q[k]))
            self.assertEqual(R[k], m.rayleigh_function(q[k], u[k]))
        # a single state broadcast against a batch
        np.testing.assert_array_equal(m.forcing(0.0, q[0], u, None)[3], m.forcing(0.0, q[0], u[3]))
        # the kinetic energy is the quadratic form of the mass matrix
        self.assertAlmostEqual(T[2] / (0.5 * u[2] @ M[2] @ u[2]), 1.0, places=12)

    def test_points_batched(self):
        m = ossicle.open("triple_pendulum")
        q = np.random.default_rng(2).standard_normal((5, len(m.coordinates)))
        u = np.random.default_rng(3).standard_normal((5, len(m.coordinates)))
        P, W, G = m.point_positions(q), m.point_velocities(q, u), m.velocity_terms(q, u)
        self.assertEqual(P.shape, (5, len(m.points), 3))
        for k in range(5):
            np.testing.assert_array_equal(P[k], m.point_positions(q[k]))
            np.testing.assert_array_equal(W[k], m.point_velocities(q[k], u[k]))
            np.testing.assert_array_equal(G[k], m.velocity_terms(q[k], u[k]))
        self.assertGreater(np.abs(G).max(), 0)  # a pendulum has centripetal terms

    def test_large_batch(self):
        q = np.zeros((100000, len(self.m.coordinates)))
        M = self.m.mass_matrix(q)
        self.assertEqual(M.shape[0], 100000)
        np.testing.assert_array_equal(M[-1], self.m.mass_matrix(q[0]))

    def test_bad_shape(self):
        with self.assertRaisesRegex(ValueError, r"q must have shape \(%d,\) or \(N, %d\), got \(3,\)"
                                    % ((len(self.m.coordinates),) * 2)):
            self.m.mass_matrix(np.zeros(3))
        with self.assertRaisesRegex(ValueError, "leading dimension"):
            self.m.forcing(0.0, self.q, self.u[:3])

    def test_linearize(self):
        lin = self.m.linearize()
        n = len(self.m.coordinates)
        self.assertEqual(lin["K"].shape, (n, n))
        self.assertEqual(lin["B"].shape, (n, len(self.m.inputs)))
        np.testing.assert_array_equal(lin["M"], self.m.mass_matrix(self.m.reference_coordinates))
        again = self.m.linearize(self.m.reference_coordinates)
        for k in "MCKB":
            np.testing.assert_array_equal(lin[k], again[k])

    def test_with_parameters_leaves_original(self):
        p0 = self.m.parameters
        m2 = self.m.with_parameters(kj=1000, Ad=55)
        i = p0["names"].index("Ad")
        self.assertEqual(m2.parameters["values"][i], 55.0)
        self.assertEqual(m2.parameters["sources"][i], "keyword argument")
        np.testing.assert_array_equal(self.m.parameters["values"], p0["values"])
        self.assertEqual(self.m.parameters["sources"][i], "default")
        self.assertNotEqual(self.m.forcing(0, self.q[0], self.u[0], [1.0])[0],
                            m2.forcing(0, self.q[0], self.u[0], [1.0])[0])
        # overrides accumulate
        m3 = m2.with_parameters(kj=2000)
        self.assertEqual(m3.parameters["values"][i], 55.0)


if __name__ == "__main__":
    unittest.main()
