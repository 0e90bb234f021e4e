"""The compiled Newmark step: the named state slots, the stages of one step (predictor,
fixed point, commit), the step loop, control periods of steps and the initial static state."""
