"""Benchmark commands (``srl-gym bench ...``): each prints a table and can write JSON.

They need the ``bench`` extra (``pip install srl-gym[bench]``): MuJoCo and Pinocchio run side by side.
"""
