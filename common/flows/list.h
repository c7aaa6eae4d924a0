/* The registered flows, in catalogue order: one SF_FLOW(NAME) line per
 * common/flows/NAME.c, which defines `const struct sf_flow_desc sf_flow_NAME`.
 * This line is all that registers a flow: the scene parser, the engine,
 * `sf-run --list-effects`, sf-init --flow and the tools that read a flow back
 * from a scene take it from the descriptor. No include guard: it is read once
 * per use. */
SF_FLOW(shear)
SF_FLOW(kolmogorov)
SF_FLOW(sin3)
SF_FLOW(harmonics)
SF_FLOW(table)
SF_FLOW(rest)
