# expect: yaml-empty


   
