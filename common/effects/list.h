/* The registered effects, in catalogue order: one SF_EFFECT(NAME) line per
 * common/effects/NAME.c, which defines `const struct sf_effect_desc
 * sf_effect_NAME`. This line is all that registers an effect: the scene
 * parser, `sf-run --list-effects`, the integrators' timestep limits and the
 * frame metadata all take it from the descriptor. No include guard: it is
 * read once per use. */
SF_EFFECT(contact)
SF_EFFECT(lubrication)
SF_EFFECT(lubrication_tangential)
SF_EFFECT(drag)
