# SPDX-License-Identifier: BSD-3-Clause
"""The goto and deliver commands' arguments (alandr.nodes.goto), without a ROS master."""
import pytest

from alandr.nodes.goto import deliver_arguments, goto_arguments


def test_goto_takes_a_goal_with_or_without_a_final_yaw():
    args = goto_arguments(['1.5', '-2', '0.25', '--frame', 'world', '--docking'])
    assert (args.x, args.y, args.yaw, args.frame, args.docking) == (1.5, -2.0, 0.25, 'world', True)
    assert goto_arguments(['1', '2']).yaw is None


@pytest.mark.parametrize('argv, shown', [(['1', '2', 'nan'], 'goal (1, 2, nan): x, y, yaw must be finite'),
                                         (['nan', '0'], 'goal (nan, 0): x, y must be finite'),
                                         (['0', 'inf', '1'], 'goal (0, inf, 1): x, y, yaw must be finite')])
def test_goto_refuses_a_goal_that_is_not_finite_with_the_values_as_given(argv, shown, capsys):
    with pytest.raises(SystemExit) as exit_:
        goto_arguments(argv)
    assert exit_.value.code == 2
    assert shown in capsys.readouterr().err


def test_deliver_arguments():
    args = deliver_arguments(['worlds/scene1.yaml', '--block', '0.6', '-0.2', '--timeout', '60'])
    assert (args.world, args.block, args.timeout) == ('worlds/scene1.yaml', [0.6, -0.2], 60.0)
    assert deliver_arguments([]).world == ''
