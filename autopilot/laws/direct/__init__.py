"""The direct law: Eq. 14 with Z_de left out of the inversion (tail-aft aircraft), its sideslip rudder and its 6-DOF
host form."""
