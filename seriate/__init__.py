"""seriate: the seriate nesting-cup scenario of Marian & Billard as a developmental-robotics stack.

Data flows one way (see README): world -> synthetic camera -> feature channels -> attention ->
object recognition -> cell assemblies -> motor targets -> IK/QP -> joint commands -> robot.
"""

__version__ = "0.1.0"
