# parts added below
