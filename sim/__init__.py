"""The floor: grid geometry, motion models, rollouts, the MuJoCo floor and its abstraction."""
