/* The contract between a generated model and the code that runs it: a plain C table
 * of sizes, names and kernel entry points, so that the runtime can use built-in models
 * and models compiled at run time into shared libraries (dlopen) the same way.
 *
 * Array layouts: matrices are row-major; q, u have n_coordinates entries; p has
 * n_parameters entries (in the order of parameter_names); in has n_inputs entries.
 * Kernels never allocate, never throw, and are safe to call from several threads. */
#ifndef OSSICLE_MODEL_ABI_H
#define OSSICLE_MODEL_ABI_H

#ifdef __cplusplus
extern "C" {
#endif

#define OSSICLE_MODEL_ABI_VERSION 2

typedef struct ossicle_model {
  int abi_version;
  const char* name;
  const char* description;
  const char* content_hash;      /* SHA-1 of the model file's text */
  const char* generator_version;
  const char* units;             /* "mg-mm-ms" or "SI" */

  int n_coordinates, n_parameters, n_inputs, n_points, n_bodies, n_dependent;
  const char* const* coordinate_names;
  const char* const* coordinate_units;
  const double* reference_coordinates;  /* the linearization point */
  const char* const* parameter_names;
  const char* const* parameter_units;
  const double* parameter_defaults;
  const char* const* input_names;
  const char* const* input_units;
  const char* const* point_names;
  const char* const* body_names;
  const int* body_mass_centre;   /* index into point_names */
  const char* const* dependent_names;

  /* M(t, q, p): n×n (t enters only through prescribed motions, e.g. a frame turning at
     a given rate; most models ignore it) */
  void (*mass_matrix)(double t, const double* q, const double* p, double* M);
  /* F(t, q, u, p, in) with M u' = F: n */
  void (*forcing)(double t, const double* q, const double* u, const double* p, const double* in,
                  double* F);
  /* Σ_lm [i,lm] u_l u_m: n (part of −F) */
  void (*velocity_terms)(double t, const double* q, const double* u, const double* p,
                         double* out);
  /* generalized forces of the applied forces and torques only: n */
  void (*applied_loads)(double t, const double* q, const double* u, const double* p,
                        const double* in, double* out);
  double (*kinetic_energy)(double t, const double* q, const double* u, const double* p);
  double (*potential_energy)(double t, const double* q, const double* p);
  double (*rayleigh_function)(double t, const double* q, const double* u, const double* p);
  /* linearized about q0 with u = 0, in = 0 and t = 0: M, C, K (n×n), B (n×n_inputs) */
  void (*linearized)(const double* q0, const double* p, double* M, double* C, double* K,
                     double* B);
  /* points from O on N: 3·n_points; velocities in N on N: 3·n_points */
  void (*point_positions)(double t, const double* q, const double* p, double* out);
  void (*point_velocities)(double t, const double* q, const double* u, const double* p,
                           double* out);
  /* angular velocity of each body in N, on N: 3·n_bodies */
  void (*body_angular_velocities)(double t, const double* q, const double* u, const double* p,
                                  double* out);
  /* the eliminated coordinates: n_dependent */
  void (*dependent_coordinates)(const double* q, const double* p, double* out);
  /* Christoffel symbols of the first kind [i,lm] at (i*n + l)*n + m, or NULL when the
     model is too large for them to be emitted */
  void (*christoffel)(double t, const double* q, const double* p, double* out);
} ossicle_model;

#ifdef __cplusplus
}
#endif

#endif
