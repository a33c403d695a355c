# One decision of the supportive planner (node /supportive_controller), published on
# /supportive_controller/decision once the observation of the action is known.
# The session bag keeps these, so 'hrc-bridge regress' can re-run the planner on them.

Header header
uint32 step               # 0-based index of the decision in the session
string action             # planner action: wait, hold H, hold V, ask hold, bring X, clear X
string observation        # what followed: none, fail, not-found, yes, no
string arm                # arm that served it (left, right), empty for speech-only actions
string robot_action       # DoAction action sent (get_pass, cleanup, hold_leg, hold_top), or empty
int16[] objects           # DoAction objects sent
string response           # DoAction response ('' on success, 'button' if the cuff press came first)
float64 p_h               # belief probability of the hold preference, after the observation
float64 p_h_before        # the same, before the action
float64 p_finished        # belief mass on the final HTM state, after the observation
string[] htm_nodes        # HTM nodes of the belief quotient (leaves in order, then clean, final)
float64[] htm_belief      # belief over those nodes, after the observation
float64 planning_time     # wall-clock seconds spent choosing the action
time start                # sim time the action started
time end                  # sim time its observation was known
