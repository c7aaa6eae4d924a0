/* The registered integrators, in catalogue order: one SF_INTEGRATOR(NAME)
 * line per common/integrators/NAME.c, which defines `const struct
 * sf_integrator_desc sf_integrator_NAME`. This line is all that registers an
 * integrator: the scene parser, the engine, `sf-run --list-effects` (and so
 * man/sf-effects.7) and the frame metadata take it from the descriptor. The
 * first is the integrator of a scene without an integrator section. No
 * include guard: it is read once per use. */
SF_INTEGRATOR(verlet)
SF_INTEGRATOR(overdamped)
