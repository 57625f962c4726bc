# ncsg: placeholder until the evaluator lands.
