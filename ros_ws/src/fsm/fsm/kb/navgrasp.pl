% navgrasp knowledge base: what the robot knows about the room and what it may do.
% Facts come from /semantic_map (table, cubes), perception (the target) and the pose
% estimate; the FSM's transitions are gated by is_goal/1 (via target_found/1) and
% can_grasp/1. One position fact per object: update_position/4 retracts, then asserts.
% Units: m, rad, s.

:- dynamic object/1, type/2, color/2, position/4, size/2, detected/2, table_top/6,
           robot_pose/3, base_goal/3, gripper_range/2, reach_tolerance/2, on_tolerance/1.

% ---- static knowledge
affords(cylinder, pick).
affords(cube, push).
affords(table, support).

% ---- rules
can_pick(X) :- type(X, T), affords(T, pick).
is_goal(X) :- color(X, red).

% X rests on the table top: inside its footprint, its centre above the top by at most
% its own height plus a tolerance.
on(X, table) :-
    position(X, PX, PY, PZ), table_top(CX, CY, Yaw, Length, Depth, Height),
    DX is PX - CX, DY is PY - CY,
    LX is cos(Yaw) * DX + sin(Yaw) * DY, LY is -sin(Yaw) * DX + cos(Yaw) * DY,
    abs(LX) =< Length / 2, abs(LY) =< Depth / 2,
    on_tolerance(Tol), PZ >= Height, PZ =< Height + Tol.

near(robot, table) :-
    robot_pose(RX, RY, _), table_top(CX, CY, _, Length, _, _),
    D is sqrt((RX - CX) ** 2 + (RY - CY) ** 2), D =< Length.

% the pads open wider than the object and close narrower than it
fits_gripper(X) :- size(X, Width), gripper_range(Closed, Open), Width > Closed, Width < Open.

% the base stands where arm_control's placement wants it, within the navigation tolerance
reachable(_X) :-
    robot_pose(RX, RY, RYaw), base_goal(GX, GY, GYaw), reach_tolerance(Dist, Ang),
    sqrt((RX - GX) ** 2 + (RY - GY) ** 2) =< Dist,
    E is atan2(sin(RYaw - GYaw), cos(RYaw - GYaw)), abs(E) =< Ang.

can_grasp(X) :- can_pick(X), fits_gripper(X), reachable(X).

% the goal object has been seen and rests on the table
target_found(X) :- is_goal(X), detected(X, _), on(X, table).

% ---- updates
update_position(Obj, X, Y, Z) :- retractall(position(Obj, _, _, _)), assertz(position(Obj, X, Y, Z)).
