"""The child acting: perception through its own camera, motor commands executed with its arm.

``perception.Perception`` turns the child's FeatureFrames into :class:`~seriate.model.retrieval.Percept`
values over the objects it learned (matched by their features); ``act.Executor`` carries out
retrieval commands with the child's arm through ``seriate.control.primitives``;
``layout.child_layout`` places the cups in the child's reach.
"""
